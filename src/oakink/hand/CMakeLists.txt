file(GLOB HAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(hand SOURCES ${HAND_SOURCES} DEPS oakink::geom nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
# The many-hands kernels: multiply-adds as FMAs in their AVX clones (batch.cpp).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/batch.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=fast)
