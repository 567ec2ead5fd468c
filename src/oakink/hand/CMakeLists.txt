file(GLOB HAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(hand SOURCES ${HAND_SOURCES} DEPS oakink::geom nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
