# libFuzzer targets for every reader of outside input (scripts/fuzz.sh TARGET SECONDS builds and
# runs one). Configured with -DOAKINK_FUZZ=ON and clang: the top CMakeLists.txt then compiles
# every module with AddressSanitizer, UndefinedBehaviorSanitizer and libFuzzer's coverage
# (-fsanitize=fuzzer-no-link); only these targets and the modules they need are built.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "OAKINK_FUZZ needs clang (Debian clang + libclang-rt-14-dev): "
                      "CC=clang CXX=clang++ cmake -DOAKINK_FUZZ=ON ..., or scripts/fuzz.sh")
endif()
find_package(ZLIB REQUIRED)
function(oakink_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE ${F_LIBS} nlohmann_json::nlohmann_json)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()
oakink_fuzz(fuzz_pickle LIBS oakink_hand)
oakink_fuzz(fuzz_obj LIBS oakink_geom)
oakink_fuzz(fuzz_ply LIBS oakink_geom)
oakink_fuzz(fuzz_hand_json LIBS oakink_hand)
oakink_fuzz(fuzz_oakhand LIBS oakink_hand)
oakink_fuzz(fuzz_npy LIBS oakink_core)
oakink_fuzz(fuzz_capture LIBS oakink_annotate)
oakink_fuzz(fuzz_sidecar LIBS oakink_repo)
