#include "data/sample.h"

#include "common/check.h"
#include "common/random.h"

namespace bbc {

Sample MakeSample(const Dataset& dataset, size_t index, const FastCache* cache,
                  const AugmentOptions* augment, const SparseOptions& sparse, uint64_t seed) {
  Sample sample;
  sample.frame = dataset.Get(index);
  if (sample.frame.depth.empty()) {
    BBC_THROW() << dataset.kind() << " frame " << sample.frame.id << ": no depth to sample from";
  }
  std::vector<Corner> corners;
  if (cache != nullptr) corners = cache->Corners(index);
  if (augment != nullptr) Augment(*augment, HashCombine(seed, 1), &sample.frame, cache ? &corners : nullptr);
  sample.gray = ToGray(sample.frame.image);
  sample.sparse = SampleSparse(sample.gray, sample.frame.depth, sparse, HashCombine(seed, 2),
                               cache != nullptr ? &corners : nullptr,
                               dataset.kind() + " frame " + sample.frame.id);
  return sample;
}

}  // namespace bbc
