#include "retarget/dds/process.hpp"

#include <semaphore.h>
#include <signal.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <utility>

namespace retarget::dds {

namespace {

// Signal handlers may only touch lock-free atomics and async-signal-safe calls (sem_post,
// signal, raise). A watcher thread turns the semaphore into a condition-variable broadcast.
std::atomic<int> g_signal{0};
sem_t g_signal_semaphore;

std::mutex g_mutex;
std::condition_variable g_shutdown_cv;
bool g_shutdown_requested = false;  // guarded by g_mutex

void MarkShutdown() {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_shutdown_requested = true;
  }
  g_shutdown_cv.notify_all();
}

extern "C" void OnShutdownSignal(int signal_number) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, signal_number)) {
    // Second signal: shutdown is stuck or the user insists. Die by the signal itself.
    ::signal(signal_number, SIG_DFL);
    ::raise(signal_number);
    return;
  }
  const int saved_errno = errno;
  ::sem_post(&g_signal_semaphore);
  errno = saved_errno;
}

void WatchSignals() {
  while (::sem_wait(&g_signal_semaphore) != 0 && errno == EINTR) {
  }
  MarkShutdown();
}

}  // namespace

void InstallShutdownHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    static_assert(std::atomic<int>::is_always_lock_free, "signal handler needs a lock-free atomic");
    ::sem_init(&g_signal_semaphore, 0, 0);
    std::thread(WatchSignals).detach();
    struct sigaction action;
    std::memset(&action, 0, sizeof(action));
    action.sa_handler = OnShutdownSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    ::sigaction(SIGINT, &action, nullptr);
    ::sigaction(SIGTERM, &action, nullptr);
    ::signal(SIGPIPE, SIG_IGN);
  });
}

void RequestShutdown() { MarkShutdown(); }

bool ShutdownRequested() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_shutdown_requested;
}

int ShutdownSignal() { return g_signal.load(); }

void WaitForShutdown() {
  std::unique_lock<std::mutex> lock(g_mutex);
  g_shutdown_cv.wait(lock, [] { return g_shutdown_requested; });
}

bool WaitForShutdownFor(std::chrono::nanoseconds timeout) {
  std::unique_lock<std::mutex> lock(g_mutex);
  if (timeout <= std::chrono::nanoseconds::zero()) return g_shutdown_requested;
  if (timeout > std::chrono::hours(24 * 365 * 100)) {
    g_shutdown_cv.wait(lock, [] { return g_shutdown_requested; });
    return true;
  }
  return g_shutdown_cv.wait_until(lock, std::chrono::steady_clock::now() + timeout,
                                  [] { return g_shutdown_requested; });
}

double WallClockSeconds() {
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  return std::chrono::duration<double>(since_epoch).count();
}

namespace {

constexpr std::array<std::pair<msg::RetargetState, std::string_view>, 9> kStateNames{{
    {msg::RetargetState::RECEIVED, "received"},
    {msg::RetargetState::REJECTED, "rejected"},
    {msg::RetargetState::PLANNED, "planned"},
    {msg::RetargetState::PLAN_FAILED, "plan_failed"},
    {msg::RetargetState::EXECUTING, "executing"},
    {msg::RetargetState::COMPLETED, "completed"},
    {msg::RetargetState::ABORTED, "aborted"},
    {msg::RetargetState::COMMAND_ACCEPTED, "command_accepted"},
    {msg::RetargetState::COMMAND_REFUSED, "command_refused"},
}};

constexpr std::array<std::pair<msg::StatusSource, std::string_view>, 4> kSourceNames{{
    {msg::StatusSource::SOURCE_PLANNER, "planner"},
    {msg::StatusSource::SOURCE_EXECUTOR, "executor"},
    {msg::StatusSource::SOURCE_PLANT_SIM, "plant_sim"},
    {msg::StatusSource::SOURCE_OTHER, "other"},
}};

constexpr std::array<std::pair<msg::InitialState, std::string_view>, 2> kInitialStateNames{{
    {msg::InitialState::FROM_REST, "from_rest"},
    {msg::InitialState::FROM_CURRENT, "from_current"},
}};

constexpr std::array<std::pair<msg::Manoeuvre, std::string_view>, 2> kManoeuvreNames{{
    {msg::Manoeuvre::MANOEUVRE_POINT, "point"},
    {msg::Manoeuvre::MANOEUVRE_STOP, "stop"},
}};

constexpr std::array<std::pair<msg::Model, std::string_view>, 4> kModelNames{{
    {msg::Model::MODEL_A, "A"},
    {msg::Model::MODEL_B, "B"},
    {msg::Model::MODEL_C, "C"},
    {msg::Model::MODEL_D, "D"},
}};

constexpr std::array<std::pair<msg::PlanStatus, std::string_view>, 7> kPlanStatusNames{{
    {msg::PlanStatus::PLAN_INVALID_PROBLEM, "invalid_problem"},
    {msg::PlanStatus::PLAN_OPTIMAL, "optimal"},
    {msg::PlanStatus::PLAN_NOT_CONVERGED, "not_converged"},
    {msg::PlanStatus::PLAN_CONDITIONS_VIOLATED, "conditions_violated"},
    {msg::PlanStatus::PLAN_SINGULAR_ARC, "singular_arc"},
    {msg::PlanStatus::PLAN_TIME_LIMIT, "time_limit"},
    {msg::PlanStatus::PLAN_FEASIBLE, "feasible"},
}};

constexpr std::array<std::pair<msg::CommandRefusal, std::string_view>, 13> kRefusalNames{{
    {msg::CommandRefusal::REFUSAL_NONE, "none"},
    {msg::CommandRefusal::REFUSAL_UNKNOWN_VEHICLE, "unknown_vehicle"},
    {msg::CommandRefusal::REFUSAL_VEHICLE_FAULTED, "vehicle_faulted"},
    {msg::CommandRefusal::REFUSAL_BAD_TARGET, "bad_target"},
    {msg::CommandRefusal::REFUSAL_NO_SEGMENTS, "no_segments"},
    {msg::CommandRefusal::REFUSAL_TOO_MANY_SEGMENTS, "too_many_segments"},
    {msg::CommandRefusal::REFUSAL_NOT_FINITE, "not_finite"},
    {msg::CommandRefusal::REFUSAL_TORQUE_BEYOND_LIMIT, "torque_beyond_limit"},
    {msg::CommandRefusal::REFUSAL_EMPTY_SEGMENT, "empty_segment"},
    {msg::CommandRefusal::REFUSAL_OVERLAP, "overlap"},
    {msg::CommandRefusal::REFUSAL_START_IN_PAST, "start_in_past"},
    {msg::CommandRefusal::REFUSAL_BEYOND_HORIZON, "beyond_horizon"},
    {msg::CommandRefusal::REFUSAL_BAD_VEHICLE_ID, "bad_vehicle_id"},
}};

template <class Enum, std::size_t N>
std::string_view NameIn(const std::array<std::pair<Enum, std::string_view>, N>& names, Enum value) {
  for (const auto& [v, name] : names) {
    if (v == value) return name;
  }
  return "unknown";
}

}  // namespace

std::string_view ToString(msg::Model model) { return NameIn(kModelNames, model); }
std::string_view ToString(msg::Manoeuvre manoeuvre) { return NameIn(kManoeuvreNames, manoeuvre); }
std::string_view ToString(msg::PlanStatus status) { return NameIn(kPlanStatusNames, status); }
std::string_view ToString(msg::CommandRefusal refusal) { return NameIn(kRefusalNames, refusal); }

std::string_view ToString(msg::RetargetState state) { return NameIn(kStateNames, state); }

std::optional<msg::RetargetState> RetargetStateFromString(std::string_view name) {
  for (const auto& [value, text] : kStateNames) {
    if (text == name) return value;
  }
  return std::nullopt;
}

bool IsFinal(msg::RetargetState state) {
  return state == msg::RetargetState::REJECTED || state == msg::RetargetState::PLAN_FAILED ||
         state == msg::RetargetState::COMPLETED || state == msg::RetargetState::ABORTED;
}

std::string_view ToString(msg::StatusSource source) { return NameIn(kSourceNames, source); }

std::string_view ToString(msg::InitialState initial_state) { return NameIn(kInitialStateNames, initial_state); }

std::optional<msg::InitialState> InitialStateFromString(std::string_view name) {
  for (const auto& [value, text] : kInitialStateNames) {
    if (text == name) return value;
  }
  return std::nullopt;
}

}  // namespace retarget::dds
