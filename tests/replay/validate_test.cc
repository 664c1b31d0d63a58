#include "replay/validate.h"

#include <cmath>

#include <gtest/gtest.h>

namespace skysep::replay {
namespace {

pb::StepRecord Good(int n) {
  pb::StepRecord r;
  r.set_num_aircraft(n);
  r.set_step_index(3);
  for (int i = 0; i < n; ++i) {
    for (float v : {1000.f, -2000.f, 1.5f, 230.f, 5e5f, 5e5f}) r.add_state(v);
    r.add_action(0.5f);
    r.add_action(-1.f);
    r.add_reward(-0.1f);
  }
  return r;
}

TEST(ValidateTest, WellFormedRecordsPass) {
  RecordLimits l;
  l.num_aircraft = 3;
  EXPECT_EQ(CheckStepRecord(Good(3), l), "");
  pb::StepRecord final_state = Good(3);
  final_state.clear_action();
  final_state.clear_reward();
  EXPECT_EQ(CheckStepRecord(final_state, l), "");
}

TEST(ValidateTest, MixedTrafficAcceptsEveryCountInItsRange) {
  RecordLimits l;
  l.num_aircraft = 6;
  l.min_aircraft = 3;
  for (int n : {3, 4, 6}) EXPECT_EQ(CheckStepRecord(Good(n), l), "") << n;
  EXPECT_EQ(CheckStepRecord(Good(2), l), "num_aircraft = 2: this run has 3 to 6");
  EXPECT_EQ(CheckStepRecord(Good(7), l), "num_aircraft = 7: this run has 3 to 6");
  pb::StepRecord short_state = Good(4);
  short_state.mutable_state()->RemoveLast();
  EXPECT_NE(CheckStepRecord(short_state, l).find("state has 23 values: must have 24"), std::string::npos);
}

TEST(ValidateTest, EachKindOfBadRecordIsNamed) {
  RecordLimits l;
  l.num_aircraft = 3;
  auto check = [&](auto mutate) {
    pb::StepRecord r = Good(3);
    mutate(&r);
    return CheckStepRecord(r, l);
  };
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_num_aircraft(4); }).find("num_aircraft = 4"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_step_index(151); }).find("step_index = 151"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->mutable_state()->RemoveLast(); }).find("state has 17"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(4, NAN); }).find("must be finite"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(0, 1e12f); }).find("|position|"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(2, -1.f); }).find("track"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_action(1, 1.5f); }).find("action[1] = 1.5"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_action(0, NAN); }).find("action[0]"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->mutable_reward()->RemoveLast(); }).find("reward 2"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_reward(0, INFINITY); }).find("reward[0]"),
            std::string::npos);
}

}  // namespace
}  // namespace skysep::replay
