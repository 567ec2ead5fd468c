find_package(GTest REQUIRED)
include(GoogleTest)

# Test helpers shared by every module's tests (paths to fixtures and ../shared/data).
add_library(oakink_testing STATIC testing/testing.cpp)
target_include_directories(oakink_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(oakink_testing PUBLIC oakink::core GTest::gtest)
target_compile_definitions(oakink_testing PRIVATE
  OAKINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OAKINK_BINARY_DIR="${PROJECT_BINARY_DIR}"
  OAKINK_EXE="$<TARGET_FILE:oakink>")
# Tests of any module may run the program (testing::run_oakink), so it is built first.
add_dependencies(oakink_testing oakink)

# Time limits (s). Code under ASan + UBSan runs about 4x slower (the suite took 51 min against
# 13; the crash test ran past its 30 min), so a sanitizer build gives its tests 5x.
set(oakink_timeout_scale 1)
if(OAKINK_SANITIZE)
  set(oakink_timeout_scale 5)
endif()
math(EXPR timeout_test "600 * ${oakink_timeout_scale}")
math(EXPR timeout_slurm "900 * ${oakink_timeout_scale}")
math(EXPR timeout_crash "1800 * ${oakink_timeout_scale}")

# One test program per module folder: tests/<module>/*.cpp -> test_<module>.
foreach(module core geom render hand oak repo ink metrics learn tink annotate image gen pipeline cluster fit serve)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(sources AND TARGET oakink_${module})
    add_executable(test_${module} ${sources})
    target_link_libraries(test_${module} PRIVATE oakink_${module} oakink_testing GTest::gtest_main oakink_warnings)
    if(module STREQUAL "learn" OR module STREQUAL "serve")
      # Their tests share a fixture made once per process (learn: a trained model; serve: a
      # quick repository): one ctest entry, not one per test.
      add_test(NAME test_${module} COMMAND test_${module})
      set_tests_properties(test_${module} PROPERTIES TIMEOUT ${timeout_test})
    else()
      gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${timeout_test})
    endif()
  endif()
endforeach()
# Command-line tests run the built program as a subprocess.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
if(sources)
  add_executable(test_cli ${sources})
  target_link_libraries(test_cli PRIVATE oakink_all oakink_testing GTest::gtest_main oakink_warnings)
  gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 60 TEST_FILTER "-CrashTest.*" PROPERTIES TIMEOUT ${timeout_test})
  # The crash and concurrency tests (about 10 minutes on one core): one entry, started first
  # (COST) so that the rest of the suite runs beside it.
  add_test(NAME cli_crash COMMAND test_cli --gtest_filter=CrashTest.*)
  set_tests_properties(cli_crash PROPERTIES TIMEOUT ${timeout_crash} COST 10000)
endif()
# Tests remove their temporary folders (testing::temp_dir, testing::process_temp_dir).
add_test(NAME tests_leave_no_files COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/testing/no_leftovers.sh $<TARGET_FILE:test_repo>)
# The sharded stages through a real one-node Slurm cluster (skipped without slurm-wlm or root).
add_test(NAME cluster_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/slurm_cluster.sh $<TARGET_FILE:oakink>)
set_tests_properties(cluster_slurm PROPERTIES TIMEOUT ${timeout_slurm} SKIP_RETURN_CODE 77)
# The Python module's tests (pytest, Debian python3-pytest), with the module built.
if(OAKINK_PYTHON_BUILT)
  add_test(NAME python_pytest
           COMMAND ${OAKINK_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_pytest PROPERTIES TIMEOUT ${timeout_test}
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;OAKINK_EXE=$<TARGET_FILE:oakink>")
endif()
# The installed C++ and Python packages (cmake --install into a temporary prefix, an outside
# project built against it): tests/package/test_package.sh.
if(OAKINK_PYTHON_BUILT)
  set(package_python ${OAKINK_PYTHON})
else()
  set(package_python none)
endif()
add_test(NAME cpp_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/test_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${package_python} $<TARGET_FILE:oakink>)
set_tests_properties(cpp_package PROPERTIES TIMEOUT ${timeout_test})
if(OAKINK_TEST_MARGINS)
  foreach(module core geom render hand oak repo ink metrics learn tink annotate image gen pipeline cluster fit serve cli)
    if(TARGET test_${module})
      target_compile_options(test_${module} PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/testing/margins.hpp)
    endif()
  endforeach()
endif()
# The server's tests also speak HTTP to it (cpp-httplib's client).
if(TARGET test_serve)
  target_link_libraries(test_serve PRIVATE PkgConfig::HTTPLIB)
endif()
# The viewer in a real browser (Debian chromium + puppeteer-core, tests/serve/browser_test.mjs);
# skipped (77) when either is missing. Screenshots of every view: <build>/screenshots/serve.
find_program(OAKINK_NODE node)
if(OAKINK_NODE)
  add_test(NAME serve_browser
           COMMAND ${OAKINK_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/serve/browser_test.mjs --oakink $<TARGET_FILE:oakink>
                   --out ${PROJECT_BINARY_DIR}/screenshots/serve)
  set_tests_properties(serve_browser PROPERTIES TIMEOUT ${timeout_test} SKIP_RETURN_CODE 77)
endif()
# The hand command tests read the rendered PNGs back.
if(TARGET test_hand)
  target_link_libraries(test_hand PRIVATE oakink_render)
endif()
