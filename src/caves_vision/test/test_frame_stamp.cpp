// The camera driver's capture time (frame_stamp.hpp).
#include <gtest/gtest.h>

#include <limits>

#include "caves_vision/frame_stamp.hpp"

using caves_vision::frame_age_s;
using caves_vision::kMaxFrameAgeS;

TEST(FrameAge, QueuedFrameIsAsOldAsItsBufferStamp) {
  // three frames of 30 Hz in the driver's queue: captured 100 ms ago
  const auto age = frame_age_s(5000.0, 4999.9e3);
  ASSERT_TRUE(age.has_value());
  EXPECT_NEAR(*age, 0.1, 1e-9);
}

TEST(FrameAge, NoStampBeforeTheFirstFrame) {
  EXPECT_FALSE(frame_age_s(5000.0, 0.0).has_value());   // OpenCV's 0 before the first capture
  EXPECT_FALSE(frame_age_s(5000.0, -1.0).has_value());  // a backend without the property
}

TEST(FrameAge, AnotherClockIsNotBelieved) {
  // a driver stamping on the wall clock (1.7e9 s) against the monotonic clock (uptime)
  EXPECT_FALSE(frame_age_s(5000.0, 1.7e12).has_value());
  // monotonic, but older than any queue of buffers holds
  EXPECT_FALSE(frame_age_s(5000.0, (5000.0 - kMaxFrameAgeS - 0.01) * 1e3).has_value());
  EXPECT_TRUE(frame_age_s(5000.0, (5000.0 - kMaxFrameAgeS + 0.01) * 1e3).has_value());
}

TEST(FrameAge, AStampAMillisecondAheadIsNotTheFuture) {
  const auto age = frame_age_s(5000.0, 5000.0005e3);
  ASSERT_TRUE(age.has_value());
  EXPECT_EQ(*age, 0.0);
  EXPECT_FALSE(frame_age_s(5000.0, 5000.1e3).has_value());
}

TEST(FrameAge, NonFiniteInputs) {
  EXPECT_FALSE(frame_age_s(5000.0, std::numeric_limits<double>::quiet_NaN()).has_value());
  EXPECT_FALSE(frame_age_s(std::numeric_limits<double>::infinity(), 4999e3).has_value());
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
