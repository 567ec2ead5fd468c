# Ink: interactions (hand, object, intent, provenance, review), contact and contactness,
# contact heat maps, handover checks and the released OakInk-Shape layout.
oakink_add_module(ink
  SOURCES
    interaction.cpp
    posed_hand.cpp
    contact.cpp
    heatmap.cpp
    handover.cpp
    oakink_shape.cpp
    synthesis.cpp
  DEPS oakink::hand oakink::oak oakink::render oakink::geom oakink::metrics nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
