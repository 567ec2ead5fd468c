#pragma once
// The render module in one include: cameras, rasteriser, images/PNG, colours, text, views.
#include "oakink/render/camera.hpp"
#include "oakink/render/color.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/raster.hpp"
#include "oakink/render/text.hpp"
#include "oakink/render/views.hpp"
