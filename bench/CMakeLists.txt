find_package(benchmark REQUIRED)
# One benchmark program per file: bench/bench_<name>.cpp -> bench_<name>.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE oakink_all benchmark::benchmark oakink_warnings)
  target_compile_definitions(${name} PRIVATE OAKINK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
# bench_serve speaks HTTP to the server (cpp-httplib's client).
if(TARGET bench_serve)
  target_link_libraries(bench_serve PRIVATE PkgConfig::HTTPLIB)
endif()
