# An outside project built against an installed oakink (tests/package/test_package.sh, run by
# ctest as `cpp_package`): what a C++ user writes.
cmake_minimum_required(VERSION 3.22)
project(oakink_package_user LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
option(WITH_ALL "Also find every module (oakink::oakink); configure only" OFF)

find_package(oakink 0.1 REQUIRED COMPONENTS hand geom)
add_executable(hand_user main.cpp)
target_link_libraries(hand_user PRIVATE oakink::hand)
target_compile_definitions(hand_user PRIVATE OAKINK_PACKAGE_VERSION="${oakink_VERSION}")
# Only what the component needs was looked for (no SQLite, Torch, Bullet or yaml-cpp).
foreach(t oakink::repo oakink::learn oakink::metrics oakink::annotate)
  if(TARGET ${t})
    message(FATAL_ERROR "COMPONENTS hand geom also loaded ${t}")
  endif()
endforeach()
if(WITH_ALL)
  find_package(oakink 0.1 REQUIRED)
  if(NOT TARGET oakink::oakink OR NOT TARGET oakink::pipeline)
    message(FATAL_ERROR "find_package(oakink) without COMPONENTS did not define oakink::oakink")
  endif()
  message(STATUS "oakink modules: ${oakink_MODULES}")
endif()
