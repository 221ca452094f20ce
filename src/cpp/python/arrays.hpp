// What every binding file shares: the NumPy array types the drivers take, the checks of their
// sizes, and the word flags as a WordSet.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dubtour/kernel.hpp"

namespace dubtour::bindings {

namespace nb = nanobind;

using CArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using CFlags = nb::ndarray<const bool, nb::c_contig, nb::device::cpu>;
using CFlags1 = nb::ndarray<const bool, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Flags1 = nb::ndarray<bool, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using CIndex = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Index = nb::ndarray<std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
// (rows, columns), row-major: the cost matrices of the order and bound passes
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using OutMatrix = nb::ndarray<double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using CFlags2 = nb::ndarray<const bool, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Flags2 = nb::ndarray<bool, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

inline void need(bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
}

template <class A>
void need_size(const A& a, std::size_t n, const char* name) {
    need(a.size() == n, std::string(name) + ": expected " + std::to_string(n) + " values");
}

// A NumPy array of `shape` that owns `v` (moved into it).
template <class T>
nb::ndarray<nb::numpy, T> to_numpy(std::vector<T>&& v, std::initializer_list<std::size_t> shape) {
    auto* owned = new std::vector<T>(std::move(v));
    nb::capsule del(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    return nb::ndarray<nb::numpy, T>(owned->data(), shape, del);
}

// A 1-d NumPy int64 array that owns `values`.
inline nb::ndarray<nb::numpy, std::int64_t> index_array(std::vector<std::int64_t>&& values) {
    const std::size_t n = values.size();
    return to_numpy(std::move(values), {n});
}

// `width` values per pair that broadcast over n pairs: row i, or row 0 for an array of one row.
struct BroadcastRows {
    const double* data;
    std::size_t step;
    BroadcastRows(const CArray& a, std::size_t n, std::size_t width, const char* name)
        : data(a.data()) {
        need(a.size() % width == 0,
             std::string(name) + ": expected rows of " + std::to_string(width) + " values");
        const std::size_t rows = a.size() / width;
        need(rows == 1 || rows == n, std::string(name) + ": expected 1 or n rows");
        step = rows == 1 ? 0 : width;
    }
    const double* operator[](std::size_t i) const { return data + step * i; }
};

// Six flags (one per word, in Word order) from p as a WordSet.
inline WordSet word_set(const bool* p) {
    WordSet s = WordSet::none();
    for (int w = 0; w < kWords; ++w)
        if (p[w]) s.bits |= static_cast<std::uint8_t>(1u << w);
    return s;
}

inline WordSet word_set(const CFlags1& allowed) {
    need(allowed.shape(0) == kWords, "allowed: expected 6 flags");
    return word_set(allowed.data());
}

}  // namespace dubtour::bindings
