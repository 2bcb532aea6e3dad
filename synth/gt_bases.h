#pragma once

// Depth bases a network could predict for a ground-truth depth map (docs/design.md, "Synthetic
// world"): the world of the depth-weight optimizer's tests and benchmark, where the right
// weights are known.

#include <opencv2/core.hpp>
#include <vector>

namespace bbc::synth {

// D·[1 + e, x̄, ȳ, x̄ȳ] for the depth map D (CV_32F, metres; 0 = none), x̄ = u/W − ½,
// ȳ = v/H − ½, with a smooth error e = amplitude·cos(πx̄ + phase_x)·cos(0.8πȳ + phase_y)
// that no weight vector removes: weights (1, 0, 0, 0) give D(1 + e), and the other three
// bases let the optimizer correct scale and tilt (the paper's D = Σ wᵢBᵢ, stated before its
// Eq. (4)). Four CV_32F maps.
std::vector<cv::Mat> GroundTruthBases(const cv::Mat& depth, double amplitude, double phase_x, double phase_y);

}  // namespace bbc::synth
