# Annotation (paper section 3.2.3, supplementary B): capture files of a lab (cameras,
# keypoints, masks, MoCap), the multi-view MANO fit, the synthetic capture simulator and
# its evaluation. yaml-cpp (private) reads the OpenCV YAML of EasyMocap's cameras.
find_package(yaml-cpp REQUIRED)
file(GLOB ANNOTATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
oakink_add_module(annotate SOURCES ${ANNOTATE_SOURCES}
  DEPS oakink::geom oakink::render oakink::hand oakink::ink oakink::repo nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp
  PACKAGES "yaml-cpp" "nlohmann_json 3")
