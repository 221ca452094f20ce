// Splitting a loop over independent items between threads: the batch calls of the core run
// on all cores (or as many as asked) with the GIL released by their bindings.
#pragma once

#include <algorithm>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace dubtour {

// The number of threads to use for `workers` (0: every core), never more than the items need
// when each thread must get at least `min_items`.
inline unsigned thread_count(unsigned workers, std::size_t n, std::size_t min_items) {
    unsigned t = workers ? workers : std::max(1u, std::thread::hardware_concurrency());
    const std::size_t useful = std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_items));
    return static_cast<unsigned>(std::min<std::size_t>(t, useful));
}

// Calls body(begin, end) on contiguous slices of [0, n), one per thread; the calling thread
// takes the first slice. An exception in a slice is rethrown after every thread has finished.
template <class Body>
void parallel_for(std::size_t n, unsigned workers, std::size_t min_items, Body&& body) {
    const unsigned t = thread_count(workers, n, min_items);
    if (t <= 1) {
        body(std::size_t{0}, n);
        return;
    }
    std::vector<std::thread> pool;
    std::vector<std::exception_ptr> errors(t);
    auto slice = [&](unsigned i) {
        try {
            body(n * i / t, n * (i + 1) / t);
        } catch (...) {
            errors[i] = std::current_exception();
        }
    };
    pool.reserve(t - 1);
    for (unsigned i = 1; i < t; ++i) pool.emplace_back(slice, i);
    slice(0);
    for (auto& th : pool) th.join();
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);
}

}  // namespace dubtour
