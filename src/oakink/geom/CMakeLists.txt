file(GLOB GEOM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
find_package(nanoflann QUIET)
oakink_add_module(geom SOURCES ${GEOM_SOURCES} DEPS oakink::core Eigen3::Eigen)
if(TARGET nanoflann::nanoflann)
  target_link_libraries(oakink_geom PRIVATE $<BUILD_INTERFACE:nanoflann::nanoflann>)  # header-only
endif()
