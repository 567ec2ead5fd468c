# The Python module `oakink` (docs/python.md): one compiled extension `oakink._oakink`
# (pybind11 from Debian: pybind11-dev, python3-pybind11) and a thin Python package around it,
# built into build/python/oakink/ (PYTHONPATH=build/python python3 -c "import oakink").
# Debian's python3 (the one python3-numpy, python3-torch and python3-pybind11 are for), not
# another python3 earlier on the PATH.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "oakink: pybind11 or the Python 3 headers not found, the Python module is not built "
                 "(scripts/setup.sh installs pybind11-dev and python3-pybind11)")
  return()
endif()
# The libraries the extension links are compiled position-independent (static libraries
# inside a shared object).
set_target_properties(oakink_core oakink_geom oakink_render oakink_hand oakink_metrics oakink_oak oakink_ink oakink_repo
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)
file(GLOB PY_EXT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(_oakink MODULE NO_EXTRAS ${PY_EXT_SOURCES})  # no LTO: the libraries are not LTO-built
target_link_libraries(_oakink PRIVATE oakink_hand oakink_geom oakink_metrics oakink_repo oakink_warnings)
target_include_directories(_oakink PRIVATE ${PROJECT_BINARY_DIR}/generated)
set(OAKINK_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/oakink)
set_target_properties(_oakink PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${OAKINK_PYTHON_DIR})
# The pure-Python files, copied at build time.
file(GLOB PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oakink/*.py ${CMAKE_CURRENT_SOURCE_DIR}/oakink/*.pyi)
set(copied)
foreach(f ${PY_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${OAKINK_PYTHON_DIR}/${name} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f}
                     ${OAKINK_PYTHON_DIR}/${name} DEPENDS ${f})
  list(APPEND copied ${OAKINK_PYTHON_DIR}/${name})
endforeach()
add_custom_target(oakink_python_files ALL DEPENDS ${copied})
add_dependencies(_oakink oakink_python_files)
set(OAKINK_PYTHON_BUILT ON PARENT_SCOPE)
set(OAKINK_PYTHON ${Python3_EXECUTABLE} PARENT_SCOPE)
# `cmake --install`: the package where Debian's python3 finds it (under /usr/local by default:
# /usr/local/lib/python3.X/dist-packages is on its sys.path, as is /usr/lib/python3.X/dist-packages).
set(OAKINK_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "Where the Python package oakink is installed, relative to the prefix")
install(DIRECTORY ${OAKINK_PYTHON_DIR} DESTINATION ${OAKINK_PYTHON_INSTALL_DIR} PATTERN "__pycache__" EXCLUDE)
set(OAKINK_PYTHON_INSTALL_DIR ${OAKINK_PYTHON_INSTALL_DIR} PARENT_SCOPE)
