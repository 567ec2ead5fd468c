# Repository-level jobs: grasp synthesis and metrics over a store, the Tink batch, the
# end-to-end build-repo pipeline and its report. Every .cpp of this folder belongs to it.
file(GLOB pipeline_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(pipeline
  SOURCES ${pipeline_sources}
  DEPS oakink::repo oakink::ink oakink::metrics oakink::learn oakink::tink oakink::render oakink::hand oakink::gen
       nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
