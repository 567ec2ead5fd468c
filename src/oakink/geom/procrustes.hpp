#pragma once
// The similarity Procrustes of the hand benchmarks' evaluators (FreiHAND's align_w_scale, which
// OakInk-HMR's PA metrics use): pred aligned onto gt. Both are centred and divided by their
// Frobenius norms plus 1e-8 (as the reference; an exact similarity is undone to about
// 1e-8 / |gt - centroid|), R and s come from scipy's orthogonal_procrustes(gt, pred) (R = U V^T
// of the SVD of gt^T pred, s the sum of its singular values; a reflection is allowed), and the
// result is pred R^T s scaled by |gt| and moved to gt's centroid. \pre same rows, at least one.
#include "oakink/geom/mesh.hpp"

namespace oakink::geom {

MatX3d align_similarity(const MatX3d& pred, const MatX3d& gt);

}  // namespace oakink::geom
