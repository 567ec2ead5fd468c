cmake_minimum_required(VERSION 3.22)
project(oakink VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the geometry and hand code is meant to be fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(OAKINK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OAKINK_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Prints every floating-point test comparison that passed within 5 % of its threshold
# (tests/testing/margins.hpp): an audit for thresholds that another machine would miss.
option(OAKINK_TEST_MARGINS "Report test comparisons that pass by a narrow margin" OFF)

# Developer builds with sanitizers: -DOAKINK_SANITIZE=address,undefined (scripts/sanitize.sh,
# the whole suite under ASan + UBSan) and -DOAKINK_FUZZ=ON (clang; the libFuzzer targets of
# fuzz/, scripts/fuzz.sh). CI builds neither.
set(OAKINK_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")
option(OAKINK_FUZZ "Build the libFuzzer targets of fuzz/ (clang; modules with ASan + UBSan + coverage)" OFF)
if(OAKINK_FUZZ)
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
elseif(OAKINK_SANITIZE)
  add_compile_options(-fsanitize=${OAKINK_SANITIZE} -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${OAKINK_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Eigen sizes the blocks of its matrix products from the cache sizes it reads with cpuid at run
# time, so the same binary summed in another order on another CPU and gave other last bits
# (and a Tink test that failed there, issue 11). Without cpuid it uses fixed sizes: the same
# binary gives the same results on every x86-64 machine.
add_compile_definitions(EIGEN_NO_CPUID)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for the project's own code only (third-party headers are SYSTEM).
add_library(oakink_warnings INTERFACE)
target_compile_options(oakink_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wno-unused-parameter)

# oakink_add_module(NAME [INTERNAL] SOURCES... DEPS ... [PRIVATE_DEPS ...] [PACKAGES "<find_package args>"...]):
# one library target per module folder, oakink_NAME, alias and exported name oakink::NAME.
# INTERNAL: part of the program only, not of the installed C++ package.
# PACKAGES are what an installed copy needs found to link the module (docs/cpp-package.md):
# a static library's private dependencies are linked by its user too.
function(oakink_add_module name)
  cmake_parse_arguments(M "INTERNAL" "" "SOURCES;DEPS;PRIVATE_DEPS;PACKAGES" ${ARGN})
  add_library(oakink_${name} STATIC ${M_SOURCES})
  target_include_directories(oakink_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(oakink_${name} PUBLIC ${M_DEPS} PRIVATE $<BUILD_INTERFACE:oakink_warnings> ${M_PRIVATE_DEPS})
  add_library(oakink::${name} ALIAS oakink_${name})
  set_target_properties(oakink_${name} PROPERTIES EXPORT_NAME ${name})
  if(M_INTERNAL)
    return()
  endif()
  # For the package's config file: the modules this one needs, and its packages.
  set(module_deps "")
  foreach(d ${M_DEPS} ${M_PRIVATE_DEPS})
    if(d MATCHES "^oakink::(.+)$")
      list(APPEND module_deps ${CMAKE_MATCH_1})
    endif()
  endforeach()
  set_property(GLOBAL APPEND PROPERTY OAKINK_MODULES ${name})
  set_property(GLOBAL PROPERTY OAKINK_MODULE_DEPS_${name} "${module_deps}")
  set_property(GLOBAL PROPERTY OAKINK_MODULE_PACKAGES_${name} "${M_PACKAGES}")
endfunction()

include(GNUInstallDirs)
configure_file(src/oakink/core/version.hpp.in ${PROJECT_BINARY_DIR}/generated/oakink/core/version.hpp)

# Modules, in the order the data flows: objects -> knowledge -> interactions -> transfer.
foreach(module core geom render hand oak repo metrics ink learn tink annotate image gen pipeline cluster fit serve)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/oakink/${module}/CMakeLists.txt)
    add_subdirectory(src/oakink/${module})
  endif()
endforeach()
# The installed C++ package: libraries, headers, oakinkConfig.cmake (docs/cpp-package.md).
include(cmake/install.cmake)
oakink_install_modules()
# Everything at once, for the program, benchmarks and integration tests.
add_library(oakink_all INTERFACE)
foreach(module core geom render hand oak repo metrics ink learn tink annotate image gen pipeline cluster fit serve)
  if(TARGET oakink_${module})
    target_link_libraries(oakink_all INTERFACE oakink_${module})
  endif()
endforeach()
add_subdirectory(src/cli)
# The Python module (pybind11), when pybind11 and the Python headers are installed.
option(OAKINK_BUILD_PYTHON "Build the Python module oakink (needs pybind11)" ON)
if(OAKINK_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(OAKINK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OAKINK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(OAKINK_FUZZ)
  add_subdirectory(fuzz)
endif()
