// The body the skeleton and skinning benchmarks run on: the shipped man
// (io::generate_body with the default parameters) when the body generator is part
// of this build, else the 19-joint tube stand-in of the tests.
#pragma once
#include <memory>

#include "components/body_asset.hpp"
#if __has_include("io/bodygen.hpp")
#include "io/bodygen.hpp"
#define SIMHUMAN_BENCH_HAS_BODYGEN 1
#else
#include "../tests/systems/tube_body.hpp"
#endif

namespace simhuman::bench {

inline const std::shared_ptr<const BodyAsset>& shipped_man() {
#ifdef SIMHUMAN_BENCH_HAS_BODYGEN
  static const std::shared_ptr<const BodyAsset> body = make_body_asset(io::generate_body(io::BodyParams{}));
#else
  static const std::shared_ptr<const BodyAsset> body = make_body_asset(test_bodies::tube_man());
#endif
  return body;
}

}  // namespace simhuman::bench
