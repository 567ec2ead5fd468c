# Software rasteriser: cameras, z-buffer rendering of meshes (colour, depth, silhouette),
# PNG input/output (stb, compiled privately into image.cpp; libpng for 16-bit depth PNGs,
# which stb cannot write) and a tiny bitmap font.
find_package(PNG REQUIRED)
oakink_add_module(render
  SOURCES camera.cpp color.cpp image.cpp raster.cpp text.cpp views.cpp
  DEPS oakink::geom
  PRIVATE_DEPS PNG::PNG
  PACKAGES "PNG")
