#pragma once
// The learn module: DeepSDF shape models per category and Tink's implicit shape interpolation.
#include "oakink/learn/deepsdf.hpp"
#include "oakink/learn/interpolation.hpp"
#include "oakink/learn/reconstruct.hpp"
#include "oakink/learn/samples.hpp"
