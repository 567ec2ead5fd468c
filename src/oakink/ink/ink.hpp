#pragma once
// The Ink module in one include: interactions, posed hands, contact, heat maps, handovers
// and the OakInk-Shape layout.
#include "oakink/ink/contact.hpp"
#include "oakink/ink/handover.hpp"
#include "oakink/ink/heatmap.hpp"
#include "oakink/ink/interaction.hpp"
#include "oakink/ink/oakink_shape.hpp"
#include "oakink/ink/posed_hand.hpp"
