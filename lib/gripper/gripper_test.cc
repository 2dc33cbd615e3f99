#include <gtest/gtest.h>

#include "core/error.h"
#include "gripper/gripper.h"

using namespace gf;

TEST(Gripper, DefaultsAreValidAndMatchTheShippedFile) {
  EXPECT_EQ(GripperModel{}.Check(), "");
  const GripperModel g = LoadGripper(FindGripperFile("robotiq_2f85"));
  EXPECT_EQ(g.name, "robotiq_2f85");
  EXPECT_DOUBLE_EQ(g.stroke_max_m, 0.085);
  EXPECT_DOUBLE_EQ(g.pad_width_m, 0.022);
  EXPECT_EQ(g.Check(), "");
}

TEST(Gripper, PadsInnerFacesAreOpeningApart) {
  const GripperModel g;
  for (double w : {0.0, 0.03, 0.085}) {
    double inner[2] = {0, 0};
    for (const auto& b : GripperBoxes(g, w)) {
      if (b.part != GripperBox::Part::kPad) continue;
      const double y = b.T_grasp_box.translation().y();
      inner[b.side > 0] = y - b.side * b.half_extents_m.y();
    }
    EXPECT_NEAR(inner[1] - inner[0], w, 1e-12);
  }
  // The palm lies entirely behind the pads (negative z), so a top-down grasp reaches the object first.
  for (const auto& b : GripperBoxes(g, 0.05))
    if (b.part == GripperBox::Part::kPalm)
      EXPECT_LT(b.T_grasp_box.translation().z() + b.half_extents_m.z(), -g.pad_length_m / 2);
}

TEST(Gripper, UnknownKeyInFileIsAnError) {
  GripperModel g;
  EXPECT_THROW(ReadOptionsYamlText("strok_max_m: 0.1\n", "bad.yaml", &g), InputError);
  g.stroke_max_m = -1;
  EXPECT_NE(g.Check(), "");
}
