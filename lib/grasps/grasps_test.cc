#include <gtest/gtest.h>
#include "grasps/grasps.h"
TEST(Grasps, Placeholder) { SUCCEED(); }
