#pragma once
// Grasp quality metrics, everything at once (see evaluator.hpp for the main entry points).
#include "oakink/metrics/close_holes.hpp"
#include "oakink/metrics/contact.hpp"
#include "oakink/metrics/convex_decomposition.hpp"
#include "oakink/metrics/convex_hull.hpp"
#include "oakink/metrics/diversity.hpp"
#include "oakink/metrics/evaluator.hpp"
#include "oakink/metrics/intersection.hpp"
#include "oakink/metrics/penetration.hpp"
#include "oakink/metrics/simulation.hpp"
