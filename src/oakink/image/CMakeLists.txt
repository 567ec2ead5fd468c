# Image benchmarks (paper section 5.1-5.2, supplementary F.1): the OakInk-Image metrics of hand
# mesh recovery and hand-object pose estimation, with the reference evaluators' conventions.
# The layout's stems, camera names and sample writer are annotate's (annotate/layout.hpp).
file(GLOB IMAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(image SOURCES ${IMAGE_SOURCES} DEPS oakink::geom oakink::hand oakink::annotate nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
