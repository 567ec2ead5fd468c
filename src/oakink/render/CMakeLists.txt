# Software rasteriser: cameras, z-buffer rendering of meshes (colour, depth, silhouette),
# PNG input/output (stb, compiled privately into image.cpp) and a tiny bitmap font.
oakink_add_module(render
  SOURCES camera.cpp color.cpp image.cpp raster.cpp text.cpp views.cpp
  DEPS oakink::geom)
