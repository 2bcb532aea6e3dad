#include "train/batch.h"

#include <map>

#include "common/check.h"
#include "common/timer.h"

namespace bbc {
namespace {

torch::Tensor ToTensor(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return torch::from_blob(f.data, {1, f.rows, f.cols}, torch::kFloat).clone();
}

}  // namespace

Batch Collate(std::vector<Sample> samples) {
  BBC_CHECK(!samples.empty());
  const cv::Size size = samples[0].frame.depth.size();
  int64_t k_max = 1;
  for (const Sample& s : samples) {
    if (s.frame.depth.size() != size) {
      BBC_THROW() << "frame " << s.frame.id << ": " << s.frame.depth.cols << "×" << s.frame.depth.rows
                  << " in a batch of " << size.width << "×" << size.height << " (set augment.crop_*)";
    }
    k_max = std::max<int64_t>(k_max, s.sparse.fit.size());
  }
  const int64_t b = samples.size();
  std::vector<torch::Tensor> gray, sparse, gt;
  torch::Tensor indices = torch::zeros({b, k_max}, torch::kLong);
  torch::Tensor depths = torch::zeros({b, k_max});
  torch::Tensor mask = torch::zeros({b, k_max});
  auto idx = indices.accessor<int64_t, 2>();
  auto dep = depths.accessor<float, 2>();
  auto msk = mask.accessor<float, 2>();
  for (int64_t i = 0; i < b; ++i) {
    const Sample& s = samples[i];
    gray.push_back(ToTensor(s.gray));
    sparse.push_back(ToTensor(RasterizeSparse(s.sparse.input, size)));
    gt.push_back(ToTensor(s.frame.depth));
    for (size_t k = 0; k < s.sparse.fit.size(); ++k) {
      // The fit uses the reported (noisy) position, rounded, with the point's depth.
      const int x = std::clamp(static_cast<int>(std::lround(s.sparse.fit.uv[k].x())), 0, size.width - 1);
      const int y = std::clamp(static_cast<int>(std::lround(s.sparse.fit.uv[k].y())), 0, size.height - 1);
      idx[i][k] = static_cast<int64_t>(y) * size.width + x;
      dep[i][k] = s.sparse.fit.depth[k];
      msk[i][k] = 1.0f;
    }
  }
  Batch batch;
  batch.gray = torch::stack(gray);
  batch.sparse = torch::stack(sparse);
  batch.gt = torch::stack(gt);
  batch.fit = {indices, depths, mask};
  batch.samples = std::move(samples);
  return batch;
}

}  // namespace bbc
