// Failure kinds: the planner decides by the kind of a failure, not by its text (issue 8).
#include "retarget/planner/planner.hpp"

#include "../src/solver.hpp"

#include <gtest/gtest.h>

#include <string>

namespace retarget::planner {
namespace {

using detail::Failure;

TEST(FailureKinds, JoinedFailuresKeepTheMostTellingKindAndEveryText) {
  Failure f;
  EXPECT_EQ(f.kind, FailureKind::kNone);
  f.Add(FailureKind::kNumerical, "Newton stalled");
  f.Add("continuation: ", Failure{FailureKind::kSingularArc, "more than 24 switches"});
  f.Add(FailureKind::kTimeLimit, "time budget exhausted");
  f.Add(FailureKind::kNumerical, "structure repair cycles");
  EXPECT_TRUE(f.SingularArc());
  EXPECT_EQ(f.text,
            "Newton stalled; continuation: more than 24 switches; time budget exhausted; structure repair cycles");
  Failure g;
  g.Add(FailureKind::kNumerical, "a");
  g.Add(FailureKind::kTimeLimit, "b");
  EXPECT_EQ(g.kind, FailureKind::kTimeLimit);
  g.Prefix("states-first: ");
  EXPECT_EQ(g.kind, FailureKind::kTimeLimit);
  EXPECT_EQ(g.text, "states-first: a; b");
}

TEST(FailureKinds, TextThatMentionsASingularArcIsNotOne) {
  // The old rule searched the message for "singular arc"; a numerical failure that happens
  // to quote it is numerical.
  Failure f;
  f.Add(FailureKind::kNumerical, "polish: the singular arc test was not reached");
  EXPECT_FALSE(f.SingularArc());
}

TEST(FailureKinds, TheSearchReportsASingularProblemByItsKind) {
  // A balanced link 2 (I4 = 0) and a pure direction: u1 is singular, so every costate search
  // from the linear guess fails on a singular arc (H_u1 vanishing with its rate, or
  // chattering), and says so by its kind.
  detail::ShootingProblem P;
  P.vehicle.model = core::Model::C;
  P.vehicle.mass.I4 = 0.0;
  P.target.angle_rad = 1.5707963267948966;
  P.target.distance = std::numeric_limits<double>::infinity();
  Costate l0;
  double tf = 0.0;
  detail::LinearGuess(P, P.target.angle_rad, &l0, &tf);
  detail::SearchSettings settings;
  detail::WorkCounters counters;
  const detail::Deadline deadline(0.0);
  detail::Extremal e;
  Failure why;
  ASSERT_FALSE(detail::SolveFromGuess(P, l0, tf, settings, &counters, deadline, &e, &why));
  EXPECT_EQ(why.kind, FailureKind::kSingularArc) << why.text;
}

}  // namespace
}  // namespace retarget::planner
