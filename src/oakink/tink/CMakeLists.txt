# Tink: transfer of grasps to new objects of a category (contact mapping along the learned
# shape path, pose refinement). Every .cpp of this folder belongs to it.
file(GLOB tink_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(tink
  SOURCES ${tink_sources}
  DEPS oakink::learn oakink::ink oakink::hand oakink::geom nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
