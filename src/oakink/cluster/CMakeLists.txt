# Beyond one machine (issue 19): the batch stages of build-repo as shards with a transactional
# merge, and their submission to Slurm as job arrays. Above pipeline: it runs the pipeline's
# stage calls; nothing below depends on it.
file(GLOB cluster_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(cluster
  SOURCES ${cluster_sources}
  DEPS oakink::pipeline oakink::repo nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
