# Learned shape models: DeepSDF auto-decoders per category (Tink's implicit shape
# interpolation). libtorch stays private to this module: only its .cpp files include it and
# no public header names a torch type (the model sits behind a pimpl); torch_support.hpp,
# the glue shared with gen (threads, strings in archives), is for torch modules' .cpp only.
find_package(Torch REQUIRED)

oakink_add_module(learn
  SOURCES samples.cpp deepsdf.cpp reconstruct.cpp interpolation.cpp torch_support.cpp
  DEPS oakink::geom
  PRIVATE_DEPS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json
  PACKAGES "Torch" "nlohmann_json 3")
