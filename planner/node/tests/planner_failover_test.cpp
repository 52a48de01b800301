// Several planners serving one fleet, without DDS (docs/PROTOCOL.md, "Several planners"):
// two PlannerServices on a simulated bus (every status each publishes is observed by both,
// every request is read by both). Ownership by rendezvous hash, a planner that stops with
// acknowledged requests, the survivor's takeover, the stopped planner's restart with its
// journal: every acknowledged request ends exactly once, admission sequences keep growing.
#include "retarget/planner_node/planner_service.hpp"
#include "service_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace retarget::planner_node {
namespace {

using lifecycle::State;
using Key = std::pair<std::string, std::uint64_t>;

config::Fleet Fleet() { return testing_support::PaperFleet(); }
using testing_support::Make;
using testing_support::SolveAll;

ServiceOptions Options(const std::string& id) {
  ServiceOptions o;
  o.planner_id = id;
  o.member_lease_s = 2.0;
  o.takeover_delay_s = 2.0;
  return o;
}

// The bus: what every planner published, seen by every live planner; exactly-once checks.
class Bus {
 public:
  void Publish(const std::vector<Publication>& pubs, const std::vector<PlannerService*>& readers) {
    for (const Publication& p : pubs) {
      if (!p.with_status) continue;
      const Key key{p.request.vehicle_id, p.request.request_id};
      history_[key].push_back(p);
      PlannerService::BusStatus s;
      s.vehicle_id = p.request.vehicle_id;
      s.request_id = p.request.request_id;
      s.admission_seq = p.admission_seq;
      s.state = p.state;
      s.reason = p.reason;
      s.superseded_by = p.superseded_by;
      s.planned_time = p.planned_time;
      for (PlannerService* r : readers) r->ObservePlannerStatus(s);
    }
  }
  // Distinct (state, reason) finals, plus "planned" (the hand-over ends the planners' part).
  std::set<std::pair<int, std::string>> Ends(const Key& key) const {
    std::set<std::pair<int, std::string>> ends;
    const auto it = history_.find(key);
    if (it == history_.end()) return ends;
    for (const Publication& p : it->second) {
      if (lifecycle::IsFinal(p.state)) ends.insert({static_cast<int>(p.state), p.reason});
      if (p.state == State::kPlanned) ends.insert({static_cast<int>(p.state), "planned"});
    }
    return ends;
  }
  std::uint64_t SeqOf(const Key& key) const {
    for (const Publication& p : history_.at(key)) {
      if (p.state == State::kReceived) return p.admission_seq;
    }
    return 0;
  }
  bool Received(const Key& key) const {
    const auto it = history_.find(key);
    if (it == history_.end()) return false;
    return std::any_of(it->second.begin(), it->second.end(),
                       [](const Publication& p) { return p.state == State::kReceived; });
  }
  std::size_t Count(const Key& key) const {
    const auto it = history_.find(key);
    return it == history_.end() ? 0 : it->second.size();
  }
  const std::map<Key, std::vector<Publication>>& history() const { return history_; }

 private:
  std::map<Key, std::vector<Publication>> history_;
};

// Two ids that split the four vehicles between them (each gets at least one).
std::pair<std::string, std::string> SplittingIds() {
  for (int i = 1; i < 100; ++i) {
    const std::string a = "p" + std::to_string(i), b = "q" + std::to_string(i);
    int of_a = 0;
    for (const auto& v : Fleet().vehicles) of_a += PlannerService::OwnerOf({a, b}, v.id) == a;
    if (of_a >= 1 && of_a <= 2) return {a, b};
  }
  return {"p", "q"};
}

TEST(PlannerOwnership, EachVehicleHasOneOwnerAndAStoppedMemberMovesOnlyItsVehicles) {
  std::vector<std::string> members{"alpha", "beta", "gamma"};
  std::map<std::string, int> load;
  std::map<std::string, std::string> owner;
  for (int i = 0; i < 300; ++i) {
    const std::string v = "v" + std::to_string(i);
    owner[v] = PlannerService::OwnerOf(members, v);
    std::vector<std::string> reversed(members.rbegin(), members.rend());
    EXPECT_EQ(PlannerService::OwnerOf(reversed, v), owner[v]) << "independent of the members' order";
    ++load[owner[v]];
  }
  for (const auto& m : members) EXPECT_GT(load[m], 60) << m << " gets a share";  // about 100 each
  const std::vector<std::string> without_beta{"alpha", "gamma"};
  for (const auto& [v, o] : owner) {
    const std::string after = PlannerService::OwnerOf(without_beta, v);
    if (o != "beta") {
      EXPECT_EQ(after, o) << v << " moved although its owner lives";
    }
    EXPECT_NE(after, "beta");
  }
  EXPECT_EQ(PlannerService::OwnerOf({}, "v1"), "");
}

TEST(PlannerOwnership, APlannerIdHeardWithAnotherNonceIsADuplicateAndAGoodbyeEndsAMembership) {
  PlannerService s(Fleet(), planner::PlannerOptions(), Options("p1"), nullptr);
  s.SetNonce(7);
  EXPECT_TRUE(s.ObservePresence("p1", 7, 0.0));   // its own sample
  EXPECT_TRUE(s.ObservePresence("p2", 9, 0.0));
  EXPECT_FALSE(s.ObservePresence("p1", 8, 0.0));  // another process with the same id
  s.Tick(0.0);
  EXPECT_EQ(s.Members(), (std::vector<std::string>{"p1", "p2"}));
  s.ObservePresence("p2", 9, 0.5, /*leaving=*/true);  // its goodbye: gone without waiting for the lease
  s.Tick(0.6);
  EXPECT_EQ(s.Members(), (std::vector<std::string>{"p1"}));
}

class TwoPlanners : public ::testing::Test {
 protected:
  void SetUp() override {
    std::tie(id_a_, id_b_) = SplittingIds();
    a_ = std::make_unique<PlannerService>(Fleet(), planner::PlannerOptions(), Options(id_a_), &journal_a_);
    b_ = std::make_unique<PlannerService>(Fleet(), planner::PlannerOptions(), Options(id_b_), &journal_b_);
    for (const auto& v : Fleet().vehicles) {
      (PlannerService::OwnerOf({id_a_, id_b_}, v.id) == id_a_ ? of_a_ : of_b_).push_back(v.id);
    }
    // Both start together: presence, membership, journal, then the startup takeover.
    Hear(0.0);
    Publish(a_->Tick(0.0));
    Publish(b_->Tick(0.0));
    Publish(a_->Recover());
    Publish(b_->Recover());
    Advance(0.0, 2.5);
    for (const auto& v : of_a_) ASSERT_TRUE(a_->Serves(v) && !b_->Serves(v)) << v;
    for (const auto& v : of_b_) ASSERT_TRUE(b_->Serves(v) && !a_->Serves(v)) << v;
  }
  std::vector<PlannerService*> Live() {
    std::vector<PlannerService*> live;
    if (a_alive_) live.push_back(a_.get());
    live.push_back(b_.get());
    return live;
  }
  void Publish(const std::vector<Publication>& pubs) { bus_.Publish(pubs, Live()); }
  void Hear(double t) {
    for (PlannerService* reader : Live()) {
      if (a_alive_) reader->ObservePresence(id_a_, 0, t);
      reader->ObservePresence(id_b_, 0, t);
    }
  }
  // Presence every 0.25 s and a Tick every 0.1 s from `from` to `to`.
  void Advance(double from, double to) {
    for (double t = from; t <= to + 1e-9; t += 0.05) {
      if (std::fmod(t + 1e-9, 0.25) < 0.05) Hear(t);
      for (PlannerService* p : Live()) Publish(p->Tick(t));
    }
  }
  // Every live planner reads the request (the request topic has one reader per planner).
  void Send(const Request& r) {
    for (PlannerService* p : Live()) Publish(p->Admit({r}));
  }
  void ExpectExactlyOnce(const Key& key) {
    const auto ends = bus_.Ends(key);
    EXPECT_EQ(ends.size(), 1u) << key.first << " request " << key.second;
  }

  std::string id_a_, id_b_;
  std::vector<std::string> of_a_, of_b_;
  journal::MemoryJournal journal_a_, journal_b_;
  std::unique_ptr<PlannerService> a_, b_;
  bool a_alive_ = true;
  Bus bus_;
};

TEST_F(TwoPlanners, EachVehicleIsServedByItsOwnerOnly) {
  std::uint64_t id = 1;
  for (const auto& v : Fleet().vehicles) Send(Make(v.id, id++, 1.0));
  Publish(SolveAll(*a_));
  Publish(SolveAll(*b_));
  id = 1;
  for (const auto& v : Fleet().vehicles) {
    const Key key{v.id, id++};
    EXPECT_TRUE(bus_.Received(key)) << v.id;
    EXPECT_EQ(bus_.SeqOf(key), 1u) << v.id;
    ExpectExactlyOnce(key);
    EXPECT_EQ(bus_.Count(key), 2u) << v.id << ": one received, one planned, from one planner";
  }
}

// The owner of `va` stops (SIGKILL) holding two acknowledged requests (one queued behind the
// other) and one it read but never acknowledged; a fourth arrives while nobody serves the
// vehicle. The survivor takes the vehicle over after lease + delay: the older acknowledged
// one is closed as superseded, the newer flown, the unacknowledged ones admitted above
// every sequence the bus showed; each ends exactly once.
TEST_F(TwoPlanners, TheSurvivorTakesOverAStoppedPlannersVehiclesAndEndsEachRequestOnce) {
  const std::string va = of_a_.front();
  Send(Make(va, 11, 1.0));
  Send(Make(va, 12, 1.2));  // supersedes 11 while queued: A closes 11 at admission
  ASSERT_TRUE(a_->TakeJob());  // A starts solving 12 and never finishes (killed)
  // 13 is read by both, but A dies before acknowledging it: B keeps it.
  Publish(b_->Admit({Make(va, 13, 1.4)}));
  a_alive_ = false;       // SIGKILL: A publishes nothing more, is heard no more
  journal_a_.Crash();
  Send(Make(va, 14, 1.6));  // sent while nobody serves va
  ASSERT_FALSE(bus_.Received({va, 14}));
  double t = 2.5;
  Advance(t, t + 1.9);  // within the lease: B waits
  EXPECT_FALSE(b_->Serves(va));
  t += 1.9;
  Advance(t, t + 2.5);  // lease over, then the takeover delay
  t += 2.5;
  ASSERT_TRUE(b_->Serves(va));
  Publish(SolveAll(*b_));
  for (std::uint64_t id : {11, 12, 13, 14}) ExpectExactlyOnce({va, id});
  // 12 (acknowledged by A, admission 2) was superseded by 13 and 14, admitted by B above it.
  EXPECT_EQ(bus_.SeqOf({va, 12}), 2u);
  EXPECT_EQ(bus_.SeqOf({va, 13}), 3u);
  EXPECT_EQ(bus_.SeqOf({va, 14}), 4u);
  const auto& h14 = bus_.history().at({va, 14});
  EXPECT_EQ(h14.back().state, State::kPlanned) << h14.back().reason;
  // A's other vehicles too: B serves all of them now.
  for (const auto& v : of_a_) EXPECT_TRUE(b_->Serves(v)) << v;
}

// The stopped planner restarts with its journal while the survivor serves its vehicles: it
// gets them back (same id), but answers nothing the survivor ended or handed over; a new
// request is admitted above the survivor's sequences.
TEST_F(TwoPlanners, ARestartedPlannerDoesNotAnswerAgainWhatTheSurvivorEnded) {
  const std::string va = of_a_.front();
  Send(Make(va, 21, 1.0));
  ASSERT_TRUE(bus_.Received({va, 21}));
  a_alive_ = false;
  journal_a_.Crash();
  Advance(2.5, 7.5);
  ASSERT_TRUE(b_->Serves(va));
  Publish(SolveAll(*b_));
  ExpectExactlyOnce({va, 21});
  b_->ObserveExecutorStatus(va, 21);  // the executor took it over
  // Restart A with its journal (21 admitted, never answered by A).
  a_ = std::make_unique<PlannerService>(Fleet(), planner::PlannerOptions(), Options(id_a_), &journal_a_);
  a_alive_ = true;
  // The durable bus history it receives at start: B's statuses and the executor's report.
  for (const auto& [key, pubs] : bus_.history()) {
    Bus replay;
    replay.Publish(pubs, {a_.get()});
  }
  a_->ObserveExecutorStatus(va, 21);
  Hear(8.0);
  const std::size_t before = bus_.Count({va, 21});
  Publish(a_->Tick(8.0));
  Publish(a_->Recover());
  Advance(8.0, 11.0);
  ASSERT_TRUE(a_->Serves(va));
  EXPECT_FALSE(b_->Serves(va));
  Publish(SolveAll(*a_));
  EXPECT_EQ(bus_.Count({va, 21}), before) << "the restarted planner said something about 21 again";
  ExpectExactlyOnce({va, 21});
  Send(Make(va, 22, 0.5));
  EXPECT_EQ(bus_.SeqOf({va, 22}), 2u);  // above B's admission of 21
}

// A planner that joins gains vehicles from a live one: the live one stops admitting them at
// once but finishes what it acknowledged; the newcomer serves them only once that is done.
TEST_F(TwoPlanners, AJoiningPlannerWaitsUntilTheLiveOwnerHasFinished) {
  // Start over with B alone serving everything.
  a_alive_ = false;
  Advance(2.5, 7.0);
  for (const auto& v : Fleet().vehicles) ASSERT_TRUE(b_->Serves(v.id)) << v.id;
  const std::string va = of_a_.front();
  Send(Make(va, 31, 1.0));
  ASSERT_TRUE(bus_.Received({va, 31}));
  // A joins (a new incarnation without a journal).
  journal::MemoryJournal fresh;
  a_ = std::make_unique<PlannerService>(Fleet(), planner::PlannerOptions(), Options(id_a_), &fresh);
  a_alive_ = true;
  for (const auto& [key, pubs] : bus_.history()) {
    Bus replay;
    replay.Publish(pubs, {a_.get()});
  }
  Hear(7.0);
  Publish(b_->Tick(7.0));
  EXPECT_FALSE(b_->Serves(va)) << "the live owner stops admitting at once";
  Publish(a_->Tick(7.0));
  Publish(a_->Recover());
  Send(Make(va, 32, 1.1));  // neither admits it yet
  EXPECT_FALSE(bus_.Received({va, 32}));
  Advance(7.0, 12.0);
  EXPECT_FALSE(a_->Serves(va)) << "31 is acknowledged and unanswered: the newcomer waits";
  Publish(SolveAll(*b_));  // B finishes 31 (planned)
  b_->ObserveExecutorStatus(va, 31);
  a_->ObserveExecutorStatus(va, 31);
  Advance(12.0, 12.5);
  ASSERT_TRUE(a_->Serves(va));
  Publish(SolveAll(*a_));
  ExpectExactlyOnce({va, 31});
  ExpectExactlyOnce({va, 32});
  EXPECT_EQ(bus_.SeqOf({va, 32}), 2u);
}

}  // namespace
}  // namespace retarget::planner_node
