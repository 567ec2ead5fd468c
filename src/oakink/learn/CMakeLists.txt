# Learned shape models: DeepSDF auto-decoders per category (Tink's implicit shape
# interpolation). libtorch stays private to this module: only deepsdf.cpp includes it and
# no public header names a torch type (the model sits behind a pimpl).
find_package(Torch REQUIRED)

oakink_add_module(learn
  SOURCES samples.cpp deepsdf.cpp reconstruct.cpp interpolation.cpp
  DEPS oakink::geom
  PRIVATE_DEPS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
