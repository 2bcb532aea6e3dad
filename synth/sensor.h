#pragma once

// The camera and depth-sensor models of the randomized world (synth/domain.h,
// docs/design.md "The training world"): what a real camera does to the image and what a
// structured-light sensor (Kinect v1, the sensor of NYUv2, TUM RGB-D and ScanNet) does to the
// depth that a real dataset calls ground truth.

#include <cstdint>

#include "synth/domain.h"
#include "synth/render.h"

namespace bbc::synth {

// White balance, vignetting, blur and JPEG compression of `frame.bgr`, in that order (the
// exposure and the sensor noise are the renderer's: RenderOptions). Deterministic.
void ApplyCameraEffects(const FrameEffects& effects, cv::Mat* bgr);

// The Kinect-like depth of an exact depth map (CV_32F metres, 0 = nothing hit) rendered with
// RenderOptions::surface_buffers: holes (0) on the far side of depth edges, on surfaces
// darker than effects.dark_albedo, where |cos| to the ray is below effects.grazing_cos, out of
// [min_depth, max_depth] and in small random dropouts; then axial noise and disparity
// quantization at the focal length `fx` of an image `width` pixels wide. Returns the exact
// depth unchanged when effects.sensor is false.
cv::Mat ApplyDepthSensor(const FrameEffects& effects, const DomainOptions& options, const RenderedFrame& frame,
                         double fx, uint64_t seed);

}  // namespace bbc::synth
