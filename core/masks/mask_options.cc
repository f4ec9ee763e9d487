#include "core/masks/mask_options.h"

#include "core/util/check.h"

namespace plantnerf::masks {
namespace {

using T = MaskOptions;

OptionTable<MaskOptions> MakeTable() {
  namespace r = rules;
  return OptionTable<T>()
      .Add("segmentation", &T::segmentation, r::OneOf({"auto", "given", "none"}),
           "plant masks: auto (given where present, else segmented), given, none", "--segmentation")
      .Add("masks_dir", &T::masks_dir, r::Any<std::filesystem::path>(),
           "folder of plant masks named after the frames (non-zero = plant)", "--masks")
      .Add("method", &T::method, r::OneOf({"best", "exg", "exg_exr", "border"}),
           "automatic segmentation: best, exg, exg_exr or border", "--segmentation-method")
      .Add("min_plant_fraction", &T::min_plant_fraction, r::InRange(0.0, 0.5),
           "an automatic mask below this plant fraction finds no plant", "--min-plant-fraction")
      .Add("max_plant_fraction", &T::max_plant_fraction, r::InHalfOpenRange(0.0, 1.0),
           "an automatic mask above this plant fraction is implausible")
      .Add("min_index_contrast", &T::min_index_contrast, r::InRange(0.0, 3.0),
           "colour index: least plant-minus-background mean index")
      .Add("min_plant_index", &T::min_plant_index, r::InRange(0.0, 3.0),
           "colour index: least plant class mean above a grey pixel's index")
      .Add("min_border_contrast", &T::min_border_contrast, r::InRange(0.0, 2.0),
           "border model: least plant-minus-background mean colour distance")
      .Add("border_noise_k", &T::border_noise_k, r::InRange(0.0, 100.0),
           "border model: threshold at most median + k robust sigmas of the border; 0: off")
      .Add("plain_border_level", &T::plain_border_level, r::InRange(0.0, 2.0),
           "best: a border noise floor at most this is a plain backdrop (border model first)")
      .Add("dark_level", &T::dark_level, r::InRange(0.0, 1.0),
           "colour index: darker pixels are background")
      .Add("border_fraction", &T::border_fraction, r::InHalfOpenRange(0.0, 0.25),
           "border model: border width as a fraction of the shorter side")
      .Add("midpoint_threshold", &T::midpoint_threshold, r::Any<bool>(),
           "refine Otsu's threshold to the midpoint of the class means")
      .Add("morph_radius_px", &T::morph_radius_px, r::NonNegative(32),
           "radius of the clean-up closing in pixels; 0: none")
      .Add("min_component_fraction", &T::min_component_fraction, r::InRange(0.0, 0.5),
           "plant regions smaller than this fraction of the image are dropped")
      .Add("hysteresis", &T::hysteresis, r::InRange(0.0, 0.95),
           "threshold hysteresis: weaker pixels joined to the plant are plant (fraction of the way "
           "to the background mean); 0: off", "--mask-hysteresis")
      .WrittenWhenSet()
      .AddCheck([](const T& o, std::string* error) {
        if (o.min_plant_fraction >= o.max_plant_fraction) {
          return FailValidation(error, fmt::format("min_plant_fraction {} must be below "
                                                   "max_plant_fraction {}",
                                                   o.min_plant_fraction, o.max_plant_fraction));
        }
        return true;
      });
}

}  // namespace

const OptionTable<MaskOptions>& MaskOptions::Table() {
  static const OptionTable<MaskOptions> table = MakeTable();
  return table;
}

bool MaskOptions::IsValid(std::string* error) const { return Table().IsValid(*this, error); }

Json MaskOptions::ToJson() const { return Table().ToJson(*this); }

void MaskOptions::UpdateFromJson(const Json& j, const std::string& context) {
  Table().UpdateFromJson(this, j, context, "mask option");
}

}  // namespace plantnerf::masks
