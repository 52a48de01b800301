#pragma once

/// @file
/// A small bounded thread-safe FIFO: DDS listener threads push, a node's own thread pops.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

namespace retarget::dds {

/// Bounded multi-producer multi-consumer FIFO. Push never blocks (a DDS listener thread must
/// not wait on the application): when the queue is full the OLDEST element is dropped and
/// counted, so a slow consumer loses old data, never the newest. Close() wakes every waiter;
/// after it, pops still drain what is left and pushes are ignored.
template <class Element>
class BlockingQueue {
 public:
  /// @param capacity maximum number of queued elements, >= 1 (0 is treated as 1).
  explicit BlockingQueue(std::size_t capacity = 4096) : capacity_(capacity == 0 ? 1 : capacity) {}

  BlockingQueue(const BlockingQueue&) = delete;
  BlockingQueue& operator=(const BlockingQueue&) = delete;

  /// Appends an element; drops the oldest one if full. Returns false if the queue is closed
  /// (element discarded).
  bool Push(Element element) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) return false;
      if (queue_.size() >= capacity_) {
        queue_.pop_front();
        ++dropped_;
      }
      queue_.push_back(std::move(element));
    }
    ready_.notify_one();
    return true;
  }

  /// Removes and returns the oldest element, or nothing if empty. Never blocks.
  std::optional<Element> TryPop() {
    std::lock_guard<std::mutex> lock(mutex_);
    return PopLocked();
  }

  /// Waits up to `timeout` for an element; nothing on timeout or when closed and empty.
  template <class Rep, class Period>
  std::optional<Element> PopFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, timeout, [this] { return !queue_.empty() || closed_; });
    return PopLocked();
  }

  /// Waits until `deadline` for an element; nothing on timeout or when closed and empty.
  template <class Clock, class Duration>
  std::optional<Element> PopUntil(std::chrono::time_point<Clock, Duration> deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_until(lock, deadline, [this] { return !queue_.empty() || closed_; });
    return PopLocked();
  }

  /// Removes and returns every queued element, oldest first. Never blocks.
  std::vector<Element> PopAll() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Element> all;
    all.reserve(queue_.size());
    for (auto& element : queue_) all.push_back(std::move(element));
    queue_.clear();
    return all;
  }

  /// Wakes every waiter and refuses further pushes.
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
  }

  /// Number of queued elements now.
  std::size_t Size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.size();
  }

  /// Number of elements dropped so far because the queue was full.
  std::uint64_t Dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

  /// The capacity given at construction (at least 1).
  std::size_t Capacity() const { return capacity_; }

 private:
  std::optional<Element> PopLocked() {
    if (queue_.empty()) return std::nullopt;
    std::optional<Element> front(std::move(queue_.front()));
    queue_.pop_front();
    return front;
  }

  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Element> queue_;
  std::uint64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace retarget::dds
