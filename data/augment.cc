#include "data/augment.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/random.h"

namespace bbc {

void AugmentOptions::Visit(OptionsVisitor& v) {
  v.Field("enabled", enabled);
  v.Field("resize_height", resize_height);
  v.Field("crop_width", crop_width);
  v.Field("crop_height", crop_height);
  v.Field("rotation_deg", rotation_deg);
  v.Field("min_scale", min_scale);
  v.Field("max_scale", max_scale);
  v.Field("flip", flip);
  v.Field("brightness", brightness);
  v.Field("contrast", contrast);
  v.Field("saturation", saturation);
}

std::string AugmentOptions::Validate() const {
  return Validator("")
      .InRange("resize_height", resize_height, 0, 8192)
      .InRange("crop_width", crop_width, 0, 8192)
      .InRange("crop_height", crop_height, 0, 8192)
      .InRange("rotation_deg", rotation_deg, 0.0, 45.0)
      .InRange("min_scale", min_scale, 0.5, 4.0)
      .Require(max_scale >= min_scale && max_scale <= 4.0, "max_scale", max_scale,
               "must be in [min_scale, 4]")
      .InRange("brightness", brightness, 0.0, 1.0)
      .InRange("contrast", contrast, 0.0, 1.0)
      .InRange("saturation", saturation, 0.0, 1.0)
      .message();
}

namespace {

void ColorJitter(const AugmentOptions& options, Rng& rng, cv::Mat* image) {
  const double b = rng.Uniform(1 - options.brightness, 1 + options.brightness);
  const double c = rng.Uniform(1 - options.contrast, 1 + options.contrast);
  const double s = rng.Uniform(1 - options.saturation, 1 + options.saturation);
  cv::Mat f;
  image->convertTo(f, CV_32F, b);
  cv::Mat gray;
  if (f.channels() == 3) {
    cv::cvtColor(f, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = f;
  }
  const double mean = cv::mean(gray)[0];
  f.convertTo(f, -1, c, mean * (1 - c));  // contrast around the mean grey
  if (f.channels() == 3) {
    cv::Mat g3;
    gray.convertTo(gray, -1, c, mean * (1 - c));
    cv::cvtColor(gray, g3, cv::COLOR_GRAY2BGR);
    cv::addWeighted(f, s, g3, 1 - s, 0.0, f);  // saturation: blend with the grey image
  }
  f.convertTo(*image, CV_8U);
}

}  // namespace

namespace {

double BaseScale(const AugmentOptions& options, int height) {
  return options.resize_height > 0 ? static_cast<double>(options.resize_height) / height : 1.0;
}

}  // namespace

cv::Size BaseResizeSize(const AugmentOptions& options, cv::Size image) { return BaseResizeSize(image, options.resize_height); }

void Augment(const AugmentOptions& options, uint64_t seed, Frame* frame, std::vector<Corner>* corners) {
  BBC_CHECK(!frame->image.empty());
  Rng rng(HashCombine(seed, 0xa9));
  const int width = frame->image.cols, height = frame->image.rows;
  const double base = BaseScale(options, height);
  const cv::Size resized = BaseResizeSize(options, frame->image.size());
  const int out_w = options.crop_width > 0 ? options.crop_width : resized.width;
  const int out_h = options.crop_height > 0 ? options.crop_height : resized.height;
  double angle = 0.0, scale = 1.0;
  bool flip = false;
  double shift_x = 0.0, shift_y = 0.0;
  if (options.enabled) {
    angle = rng.Uniform(-options.rotation_deg, options.rotation_deg);
    scale = rng.Uniform(options.min_scale, options.max_scale);
    flip = options.flip && (rng.Next() & 1);
  }
  const double zoom = base * scale;
  // Output size of the warped image before cropping; the crop is random inside it.
  const double warped_w = width * zoom, warped_h = height * zoom;
  if (options.enabled) {
    shift_x = rng.Uniform(0, std::max(0.0, warped_w - out_w));
    shift_y = rng.Uniform(0, std::max(0.0, warped_h - out_h));
  } else {
    shift_x = std::max(0.0, (warped_w - out_w) / 2);
    shift_y = std::max(0.0, (warped_h - out_h) / 2);
  }
  if (warped_w + 0.5 < out_w || warped_h + 0.5 < out_h) {
    BBC_THROW() << frame->id << ": image " << width << "×" << height << " resized by " << zoom
                << " is smaller than the " << out_w << "×" << out_h << " crop";
  }
  // Pixel-centre map: p' = zoom · R(angle) (p + 0.5 − c) + c' − 0.5 − shift, then the flip.
  const cv::Point2d centre(width / 2.0, height / 2.0);
  cv::Mat M = cv::getRotationMatrix2D(cv::Point2f(0, 0), angle, zoom);  // 2×3, CV_64F
  const double tx = -(M.at<double>(0, 0) * (centre.x - 0.5) + M.at<double>(0, 1) * (centre.y - 0.5)) +
                    warped_w / 2 - 0.5 - shift_x;
  const double ty = -(M.at<double>(1, 0) * (centre.x - 0.5) + M.at<double>(1, 1) * (centre.y - 0.5)) +
                    warped_h / 2 - 0.5 - shift_y;
  M.at<double>(0, 2) = tx;
  M.at<double>(1, 2) = ty;
  if (flip) {
    for (int k = 0; k < 3; ++k) M.at<double>(0, k) = -M.at<double>(0, k);
    M.at<double>(0, 2) += out_w - 1;
  }
  const auto map = [&M](double u, double v) {
    return cv::Point2d(M.at<double>(0, 0) * u + M.at<double>(0, 1) * v + M.at<double>(0, 2),
                       M.at<double>(1, 0) * u + M.at<double>(1, 1) * v + M.at<double>(1, 2));
  };

  cv::Mat image, depth;
  cv::warpAffine(frame->image, image, M, cv::Size(out_w, out_h), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  if (!frame->depth.empty()) {
    cv::warpAffine(frame->depth, depth, M, cv::Size(out_w, out_h), cv::INTER_NEAREST,
                   cv::BORDER_CONSTANT, cv::Scalar(0));
    depth /= scale;  // zooming in by s is moving s times closer
  }
  if (options.enabled) ColorJitter(options, rng, &image);

  // Intrinsics: focal lengths scale with the zoom; the principal point moves with the warp.
  // (An in-plane rotation or a mirror is not a pinhole camera change; this is the usual
  // approximation of the depth-completion pipelines.)
  const cv::Point2d principal = map(frame->camera.cx(), frame->camera.cy());
  frame->camera = PinholeCamera(frame->camera.fx() * zoom, frame->camera.fy() * zoom, principal.x,
                                principal.y, out_w, out_h);
  frame->image = image;
  frame->depth = depth;
  if (corners != nullptr) {
    std::vector<Corner> moved;
    for (const Corner& c : *corners) {
      const cv::Point2d p = map(c.u, c.v);
      if (p.x >= 0 && p.y >= 0 && p.x <= out_w - 1 && p.y <= out_h - 1) {
        moved.push_back({static_cast<float>(p.x), static_cast<float>(p.y), c.score});
      }
    }
    *corners = moved;
  }
}

}  // namespace bbc
