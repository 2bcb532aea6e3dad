#pragma once

// The synthetic world (docs/design.md, "Synthetic world"): the options of a generated
// dataset, its scenes (rooms with furniture, textures, lights), their continuous camera paths
// and the renders a sensor would see. Depends on common/ only; the dataset formats that store
// it are written by data/ (data/synth_dataset.h), which the world does not know.

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/camera.h"
#include "common/json_io.h"
#include "common/options.h"
#include "synth/render.h"
#include "synth/scene.h"
#include "synth/trajectory.h"

namespace bbc::synth {

struct SynthOptions {
  // Number of scenes (rooms) to generate.
  int scenes = 4;
  // Frames per scene.
  int frames = 60;
  // Image size in pixels.
  int width = 320;
  int height = 240;
  // Seed of the whole dataset; scene i uses a seed derived from (seed, i).
  int seed = 1;
  // Focal length as a multiple of the width (NYUv2's Kinect: 518.9 / 640 ≈ 0.81).
  double focal_scale = 0.81;
  // Frame rate of the trajectories.
  double fps = 30.0;
  // Walking speed, m/s.
  double speed = 0.35;
  // Share of frames in fast-motion bursts, and the burst speed-up.
  double fast_motion_share = 0.15;
  double fast_motion_factor = 3.0;
  // Hand-shake amplitude, degrees.
  double shake_deg = 0.8;
  // Sensor noise of the 8-bit image, grey levels (σ).
  double image_noise = 1.0;
  // Depth PNG scale: stored value = metres × depth_scale (5000 as TUM: 0.2 mm steps, ≤ 13.1 m).
  double depth_scale = 5000.0;
  // Chord error allowed when tessellating curved shapes for the GT mesh, metres.
  double mesh_tolerance = 2.5e-4;
  // Frames shown in each scene's preview.png.
  int preview_frames = 4;
  // Furniture pieces per room.
  int min_objects = 7;
  int max_objects = 12;
  // Real-dataset formats (--format other than native) are written at the dataset's own
  // resolution (NYUv2 640×480, ScanNet 1296×968 colour / 640×480 depth, TUM 640×480,
  // EuRoC 752×480) times this factor; width/height apply to the native layout only.
  double format_scale = 1.0;
  // Real-dataset formats: every val_every-th scene is held out (NYUv2 test split,
  // sparse-to-dense val/official); 0 = none.
  int val_every = 4;
  // The stream (data.kind synth-stream, data/synth_stream.h): held-out frames of the test
  // split (rooms no training frame comes from), and frames drawn from each streamed room.
  int stream_test_frames = 120;
  int stream_views_per_room = 2;
  // Render ahead (training split only): each rendered view is used stream_reuse times, in a
  // pool of stream_pool views that the stream walks stream_reuse times over before the next
  // pool, so that a view's uses are stream_pool frames apart; each use gets its own
  // augmentation and sparse points (the trainer's seed is the frame's index). 1: every frame
  // a new view, as before.
  int stream_reuse = 1;
  int stream_pool = 128;
  // Domain randomization (synth/domain.h; section synth.domain). Off: the classic world.
  DomainOptions domain;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;

  PinholeCamera Camera() const;
  SceneOptions Scenes() const;
};

// The seed of scene `index` of a dataset with seed `seed`.
uint64_t SceneSeed(int seed, int index);
// "scene_%04d".
std::string SceneName(int index);
// Scene `index` of the dataset described by `options` (its name is "scene_%04d").
Scene MakeScene(const SynthOptions& options, int index);
// The scene as JSON (shapes, materials, lights, footprints).
Json SceneToJson(const Scene& scene);

// One scene of a dataset, continuous in time: what the format writers sample from.
class SynthSequence {
 public:
  // The camera path runs options.frames / fps seconds.
  SynthSequence(const SynthOptions& options, int index, double fps);
  // The same for a scene made elsewhere (the stream's rooms, data/synth_stream.h). Throws
  // bbc::Error when the room has no collision-free camera path.
  SynthSequence(const SynthOptions& options, Scene scene, double fps);
  const Scene& scene() const { return scene_; }
  const CameraPath& path() const { return *path_; }
  double duration() const { return path_->duration(); }
  // Renders at `time` with the options' sensor noise, seeded by (scene, noise_key). With the
  // domain randomization on, the frame's camera effects and depth sensor (synth/sensor.h) are
  // drawn from (scene, noise_key) and applied: `depth` is then what the sensor measured.
  RenderedFrame Render(const PinholeCamera& camera, double time, uint64_t noise_key) const;
  RenderedFrame RenderRays(int width, int height, const RayFunction& ray_in_cam, double time,
                           uint64_t noise_key) const;

 private:
  SynthOptions options_;
  Scene scene_;
  std::unique_ptr<CameraPath> path_;
};

// A real dataset's camera at options.format_scale.
PinholeCamera ScaledCamera(const PinholeCamera& native, double scale);
// Whether scene `index` is held out for validation/test by options.val_every.
bool IsValScene(const SynthOptions& options, int index);

// Pictures of a scene: the top view with the camera path (blue → red over time), and a
// bird's-eye render from a top corner of the room.
cv::Mat DrawTrajectory(const Scene& scene, const std::vector<StampedPose>& poses);
cv::Mat RenderOverview(const Scene& scene);

}  // namespace bbc::synth
