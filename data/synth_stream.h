#pragma once

// data.kind synth-stream: rooms of the synthetic world (synth/world.h, with the domain
// randomization of synth/domain.h when it is on) rendered on demand, in the data-loading
// threads, instead of read from disk (docs/design.md, "The training world").
//
//   split     frames                                        rooms
//   train     unbounded (indices < 2^40, walked in order)   fresh: room r of the training key
//   test      synth.stream_test_frames                      held out: room r of the test key
//   all       as train
//
// Rendering ahead (synth.stream_reuse K > 1, training split): frame i shows view v(i) =
// (i div PK)·P + (i mod PK) mod P, P = synth.stream_pool: each view is rendered once and used
// K times, P frames apart (the trainer gives each use its own augmentation and sparse points),
// and the last P + 8 views are kept rendered. K = 1: v(i) = i.
//
// View v is view (v mod V) of room (v div V), V = synth.stream_views_per_room: a point of the
// room's camera path at a time drawn from (seed, split, i), seen by a camera whose intrinsics
// are drawn from synth.domain.focal_scale and principal_jitter (the classic world: the fixed
// synth camera). Every frame is a function of (synth options, split, i) only: the stream is
// reproducible, independent of thread counts and of the order frames are asked for, so the
// trainer's exact resume holds for it. Frames are synth.width × synth.height.

#include <memory>

#include "data/dataset.h"
#include "synth/world.h"

namespace bbc {

std::unique_ptr<Dataset> OpenSynthStream(const DatasetOptions& options, const synth::SynthOptions& world);

// The camera of room `room_seed` (its intrinsics drawn from the domain's ranges).
PinholeCamera StreamCamera(const synth::SynthOptions& world, uint64_t room_seed);

}  // namespace bbc
