#include <gtest/gtest.h>

#include "io/clock_text.h"

namespace slv {
namespace {

TEST(ClockText, MinutesAndSecondsBelowAnHourThenHoursInFront) {
  EXPECT_EQ(clock_text(0), "0:00");
  EXPECT_EQ(clock_text(65.4), "1:05");
  EXPECT_EQ(clock_text(3599.4), "59:59");
  EXPECT_EQ(clock_text(3599.6), "1:00:00");
  EXPECT_EQ(clock_text(3909), "1:05:09");
  EXPECT_EQ(clock_text(-3), "0:00");  // an ETA past its time
}

}  // namespace
}  // namespace slv
