#include "net/net_options.h"

namespace bbc {

void NetOptions::Visit(OptionsVisitor& v) {
  v.Field("num_bases", num_bases);
  v.Field("image_stem", image_stem);
  v.Field("depth_stem", depth_stem);
  v.Field("mask_channel", mask_channel);
  v.Field("input_fill", input_fill);
  v.Field("fill_basis", fill_basis);
  v.Field("encoder_blocks", encoder_blocks);
  v.Field("encoder_channels", encoder_channels);
  v.Field("decoder_channels", decoder_channels);
  v.Field("head_channels", head_channels);
  v.Field("confidence_head", confidence_head);
  v.Field("norm", norm);
  v.Field("image_mean", image_mean);
  v.Field("image_std", image_std);
  v.Field("depth_norm", depth_norm);
}

std::string NetOptions::Validate() const {
  bool positive = true;
  for (int c : encoder_channels) positive = positive && c > 0;
  for (int c : decoder_channels) positive = positive && c > 0;
  for (int b : encoder_blocks) positive = positive && b > 0;
  return Validator("")
      .InRange("num_bases", num_bases, 1, 256)
      .InRange("image_stem", image_stem, 1, 4096)
      .InRange("depth_stem", depth_stem, 1, 4096)
      .Require(!encoder_blocks.empty() && encoder_blocks.size() <= 6, "encoder_blocks",
               encoder_blocks.size(), "needs 1 to 6 stages")
      .Require(encoder_channels.size() == encoder_blocks.size(), "encoder_channels",
               encoder_channels.size(), "needs one width per encoder stage")
      .Require(decoder_channels.size() == encoder_blocks.size(), "decoder_channels",
               decoder_channels.size(), "needs one width per encoder stage")
      .Require(positive, "encoder_channels", "…", "widths and block counts must be > 0")
      .InRange("head_channels", head_channels, 1, 4096)
      .OneOf("norm", norm, {"batch", "group"})
      .OneOf("input_fill", input_fill, {"none", "nearest", "linear"})
      .OneOf("fill_basis", fill_basis, {"none", "add", "scale"})
      .Require(fill_basis == "none" || input_fill != "none", "fill_basis", fill_basis, "needs input_fill")
      .Positive("image_std", image_std)
      .Positive("depth_norm", depth_norm)
      .message();
}

int NetOptions::Stride() const { return 1 << encoder_blocks.size(); }

}  // namespace bbc
