oakink_add_module(oak
  SOURCES taxonomy.cpp phrases.cpp object.cpp aperture.cpp knowledge.cpp implicit.cpp decimate.cpp library.cpp library_tools.cpp
    library_devices.cpp
  DEPS oakink::geom nlohmann_json::nlohmann_json
  PACKAGES "nlohmann_json 3")
