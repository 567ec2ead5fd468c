# Image benchmarks (paper section 5.1-5.2, supplementary F.1): the OakInk-Image layout, the
# exporter that renders a repository's grasps into it, the splits, the metrics of hand mesh
# recovery and hand-object pose estimation with the reference evaluators' conventions, and
# two small libtorch baselines. The layout's stems, camera names, sample writer and the
# capture simulator are annotate's. libtorch stays private: only baseline.cpp includes it and
# no public header names a torch type; learn's torch_support (threads, strings in
# checkpoints) is shared with the DeepSDF and generation code.
find_package(Torch REQUIRED)
file(GLOB IMAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(image SOURCES ${IMAGE_SOURCES}
  DEPS oakink::geom oakink::hand oakink::render oakink::annotate nlohmann_json::nlohmann_json
  PRIVATE_DEPS oakink::learn ${TORCH_LIBRARIES}
  PACKAGES "nlohmann_json 3" "Torch")
