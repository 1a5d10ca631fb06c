#include "dsrl/experiment/sweep/jobs.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
#include <thread>

#include "dsrl/core/error.h"

namespace dsrl::experiment {

void run_jobs(const std::vector<Job>& jobs, int workers, bool progress) {
  require(workers >= 1, "jobs must be >= 1 (got {})", workers);
  const auto start = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  int done = 0;
  std::exception_ptr failure;
  std::mutex mutex;
  auto worker = [&]() {
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      try {
        const std::string line = jobs[j]();
        const std::lock_guard<std::mutex> lock(mutex);
        ++done;
        if (progress) {
          const double seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          std::fprintf(stderr, "[%d/%zu %.0f s] %s\n", done, jobs.size(), seconds, line.c_str());
        }
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = jobs.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(workers, static_cast<int>(jobs.size())); ++t)
    pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace dsrl::experiment
