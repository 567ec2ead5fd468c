# `cmake --install build [--prefix P]`: the module libraries with their public headers, and a
# CMake package (docs/cpp-package.md):
#   find_package(oakink 0.1 REQUIRED COMPONENTS hand)   # or no COMPONENTS: every module
#   target_link_libraries(app PRIVATE oakink::hand)      # oakink::oakink = all modules
# Each module is its own export set (oakink-<module>-targets.cmake), so a component loads
# only the modules and the packages it needs: hand needs Eigen and nlohmann_json (headers),
# repo SQLite, learn / gen / tink / pipeline libtorch, annotate yaml-cpp.
include(CMakePackageConfigHelpers)
set(OAKINK_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/oakink CACHE STRING
    "Where oakinkConfig.cmake is installed, relative to the prefix")

# Called after the modules are added: installs each and writes the config file.
function(oakink_install_modules)
  get_property(modules GLOBAL PROPERTY OAKINK_MODULES)
  set(table "")
  foreach(m ${modules})
    install(TARGETS oakink_${m} EXPORT oakink-${m} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(EXPORT oakink-${m} NAMESPACE oakink:: FILE oakink-${m}-targets.cmake DESTINATION ${OAKINK_INSTALL_CMAKEDIR})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/oakink/${m} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/oakink
            FILES_MATCHING PATTERN "*.hpp")
    get_property(deps GLOBAL PROPERTY OAKINK_MODULE_DEPS_${m})
    get_property(packages GLOBAL PROPERTY OAKINK_MODULE_PACKAGES_${m})
    string(REPLACE ";" "|" packages "${packages}")  # one package spec per |, its words by spaces
    string(APPEND table "set(_oakink_deps_${m} \"${deps}\")\nset(_oakink_packages_${m} \"${packages}\")\n")
  endforeach()
  install(FILES ${PROJECT_BINARY_DIR}/generated/oakink/core/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/oakink/core)
  set(OAKINK_MODULE_LIST "${modules}")
  set(OAKINK_MODULE_TABLE "${table}")
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/oakinkConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/package/oakinkConfig.cmake
                                INSTALL_DESTINATION ${OAKINK_INSTALL_CMAKEDIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/package/oakinkConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/package/oakinkConfig.cmake ${PROJECT_BINARY_DIR}/package/oakinkConfigVersion.cmake
          DESTINATION ${OAKINK_INSTALL_CMAKEDIR})
endfunction()
