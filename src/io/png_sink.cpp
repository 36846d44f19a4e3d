#include "io/png_sink.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/png.h"

namespace partsim {

namespace {

struct Job {
  std::uint64_t seq = 0;  // push order: the order of publication
  int frameIndex = 0;
  Image image;
};

struct Ready {  // encoded and written under a temporary name, waiting for its turn
  std::string tmp;
  std::string path;
  int frameIndex = 0;
};

}  // namespace

struct PngSink::Impl {
  std::string dir;
  int maxQueued = 1;
  std::vector<std::thread> threads;

  // Queue state, guarded by `m`.
  std::mutex m;
  std::condition_variable notEmpty, notFull;
  std::deque<Job> queue;
  std::uint64_t nextSeq = 0;
  bool closing = false;   // finish(): drain the queue, then stop
  bool stopping = false;  // destructor: drop the queue, stop now
  bool finished = false;
  std::exception_ptr error;
  std::atomic<bool> aborted{false};  // error or stopping: publish nothing more

  // Publication state, guarded by `pm` (never locked while holding `m`).
  std::mutex pm;
  std::map<std::uint64_t, Ready> ready;
  std::uint64_t nextPublish = 0;
  PublishObserver observer;

  std::atomic<std::int64_t> encodeNs{0};

  std::string pathFor(int frameIndex) const { return dir + "/" + frameName(frameIndex); }

  void recordError(std::exception_ptr e) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (!error) error = std::move(e);
      aborted = true;
      queue.clear();
    }
    notEmpty.notify_all();
    notFull.notify_all();
    discardReady();
  }

  void discardReady() {
    std::lock_guard<std::mutex> lock(pm);
    for (auto& [seq, r] : ready) removeQuietly(r.tmp);
    ready.clear();
  }

  void publish(std::uint64_t seq, Ready r) {
    std::lock_guard<std::mutex> lock(pm);
    if (aborted) {
      removeQuietly(r.tmp);
      return;
    }
    ready.emplace(seq, std::move(r));
    for (auto it = ready.find(nextPublish); it != ready.end(); it = ready.find(nextPublish)) {
      Ready cur = std::move(it->second);
      ready.erase(it);
      ++nextPublish;
      publishFile(cur.tmp, cur.path);  // throws RunError (and removes tmp) on failure
      if (observer) observer(cur.frameIndex, cur.path);
    }
  }

  void work() {
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(m);
        notEmpty.wait(lock, [&] { return stopping || error || closing || !queue.empty(); });
        if (stopping || error || queue.empty()) return;  // queue empty here means closing
        job = std::move(queue.front());
        queue.pop_front();
      }
      notFull.notify_one();
      try {
        const auto t0 = std::chrono::steady_clock::now();
        const std::string path = pathFor(job.frameIndex);
        std::string tmp;
        {
          std::vector<std::uint8_t> bytes;
          try {
            bytes = encodePng(job.image);
          } catch (const RunError& e) {
            throw RunError("cannot write '" + path + "': " + e.what());
          }
          job.image = Image();  // free the pixels before the write
          tmp = writeTempFile(path, bytes.data(), bytes.size());
        }
        encodeNs += std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
        publish(job.seq, Ready{std::move(tmp), path, job.frameIndex});
      } catch (...) {
        recordError(std::current_exception());
        return;
      }
    }
  }

  void joinAll() {
    for (auto& t : threads)
      if (t.joinable()) t.join();
  }
};

PngSink::PngSink(std::string dir, int workers, int maxQueued) : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError("output folder '" + dir + "' does not exist or is not a folder");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw InputError("output folder '" + dir + "' is not writable");
  }
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  impl_->dir = std::move(dir);
  impl_->maxQueued = std::max(1, maxQueued);
  const int n = std::max(1, workers);
  impl_->threads.reserve(static_cast<std::size_t>(n));
  try {
    for (int i = 0; i < n; ++i) impl_->threads.emplace_back([this] { impl_->work(); });
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(impl_->m);
      impl_->stopping = true;
    }
    impl_->notEmpty.notify_all();
    impl_->joinAll();
    throw;
  }
}

PngSink::~PngSink() {
  if (!impl_) return;
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    if (!impl_->finished) {
      impl_->stopping = true;
      impl_->aborted = true;
      impl_->queue.clear();
    }
  }
  impl_->notEmpty.notify_all();
  impl_->notFull.notify_all();
  impl_->joinAll();
  impl_->discardReady();  // temporaries of images that were never published
}

void PngSink::setPublishObserver(PublishObserver observer) {
  std::lock_guard<std::mutex> lock(impl_->pm);
  impl_->observer = std::move(observer);
}

void PngSink::push(int frameIndex, Image image) {
  Impl& s = *impl_;
  std::unique_lock<std::mutex> lock(s.m);
  if (s.error) std::rethrow_exception(s.error);
  if (s.closing || s.stopping) throw RunError("PngSink::push after finish()");
  s.notFull.wait(lock, [&] {
    return s.error || s.closing || s.stopping || static_cast<int>(s.queue.size()) < s.maxQueued;
  });
  if (s.error) std::rethrow_exception(s.error);
  if (s.closing || s.stopping) throw RunError("PngSink::push after finish()");
  s.queue.push_back(Job{s.nextSeq++, frameIndex, std::move(image)});
  lock.unlock();
  s.notEmpty.notify_one();
}

void PngSink::finish() {
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.m);
    s.closing = true;
  }
  s.notEmpty.notify_all();
  s.joinAll();
  std::lock_guard<std::mutex> lock(s.m);
  if (s.error) std::rethrow_exception(s.error);
  s.finished = true;
}

double PngSink::encodeSeconds() const { return static_cast<double>(impl_->encodeNs.load()) * 1e-9; }

std::string PngSink::frameName(int frameIndex) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%05d.png", frameIndex);
  return buf;
}

}  // namespace partsim
