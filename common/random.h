#pragma once

// Seeding and random numbers shared by the synthetic world, the sparse sampler, augmentation,
// the trainer's permutation and dataset identities: small, deterministic and portable (the
// std distributions differ between standard libraries, these do not).

#include <cstdint>

namespace bbc {

// 64-bit mix of two integers (splitmix64 finalizer): derives seeds (e.g. per epoch, per
// frame) and is the basis of all procedural noise.
uint64_t HashCombine(uint64_t a, uint64_t b);

// splitmix64 generator.
class Rng {
 public:
  explicit Rng(uint64_t seed);
  uint64_t Next();
  // Uniform in [lo, hi).
  double Uniform(double lo = 0.0, double hi = 1.0);
  // Uniform integer in [lo, hi].
  int UniformInt(int lo, int hi);
  double Normal();

 private:
  uint64_t state_;
};

}  // namespace bbc
