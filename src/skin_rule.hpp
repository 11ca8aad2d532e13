#pragma once
// The neighbour skin of the next list, from how fast the last one was used
// up. A thin skin means short lists and frequent builds, a thick one the
// reverse, and which pays changes within one run: right after a preparation
// a few fast particles use up a skin of 0.1 <d> in 24 steps at N = 27000,
// while a jammed packing under slow compression keeps a list for 10^4 steps
// and more. No bit depends on the skin (kernels/neighbours.hpp), so the
// engine may change it at every build.
//
// The model: a step costs E(s) + B / life(s) list entries per particle, the
// force pass over E(s) entries and a build (B entries' worth) spread over the
// list's life. E grows by k = 13-14 entries per particle per <d> of skin,
// and the life grows in proportion to s (particles crossing the skin at
// their speed; both measured at N = 3375 and 27000, bench/README.md,
// "Why the ratio fell ..., and the skin"). The minimum is at s* = sqrt(B / k * u), u = s / life the skin
// used up per step. A build costs B = 130-170 entries there, so B / k is
// 10-13 <d>, but the fastest skins measured on the fresh states (0.3-0.4 <d>
// at N = 27000, 0.2-0.3 at 3375, on one and two threads) lay where B / k =
// 40 <d> puts s*: the lives grow a little faster than s, and on two threads
// a build costs more. With near rows (below) the force pass no longer runs
// over the build's skin, and 60 <d> measured 1-3% faster than 40 at both
// sizes and thread counts (bench/README.md, step 24). The optimum is flat,
// within a few per cent over a factor 1.5 in s.
//
// The profile's skin is the floor: where lists last, the rate's default
// measured fastest (src/profile.cpp, default_skin), and the rule thickens
// the skin only when lists are used up fast. Each list's skin follows the
// last one's use alone: the regime changes within a few lists' lives (a
// preparation ends, an event starts), and an average would lag behind it.
//
// Near rows (kernels/neighbours.hpp, keep_near) follow the same model with
// their own cost: filtering a build's rows costs F entries per particle,
// not B, so their cheapest skin is sqrt(F / k * u), thinner than the
// build's. Where it is (lists used up fast), the force pass runs over near
// rows, filtered again from the build as often as they are used up, and
// the build lasts as long as its own skin allows.
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace jamdem {

class SkinRule {
 public:
  // Skins in absolute lengths; mean_diameter sets B / k and the ceiling.
  SkinRule(double floor, double mean_diameter)
      : floor_(floor),
        ceiling_(std::max(floor, kCeiling * mean_diameter)),
        scale_(kCostRatio * mean_diameter),
        near_scale_(kNearCostRatio * mean_diameter) {}

  double floor() const { return floor_; }
  // The cheapest skin where lists are used up at `use` per step.
  double skin_for(double use) const { return std::clamp(std::sqrt(scale_ * use), floor_, ceiling_); }
  // The cheapest skin of near rows used up at `use` per step.
  double near_skin_for(double use) const { return std::clamp(std::sqrt(near_scale_ * use), floor_, ceiling_); }
  // Whether a list of skin `skin`, with `left` of it still unused and used
  // up at `use` per step, is worth building again now at skin_for(use): when
  // the entries saved over its remaining life pay for the build,
  // k (skin - s*) left / use > B. A thick list left from a hot stretch (a
  // preparation, an event) would otherwise last long at the cost of its
  // long rows. Asked only of lists kAge steps old, whose use says what it is.
  bool worth_thinning(double skin, double left, double use) const {
    const double thinner = skin_for(use);
    if (!(skin > thinner)) return false;
    return use <= 0 || (skin - thinner) * (left / use) > scale_;
  }
  // The same for rows that near rows would replace: filtered again at
  // near_skin_for(use), for F.
  bool worth_filtering(double skin, double left, double use) const {
    const double thinner = near_skin_for(use);
    if (!(skin > thinner)) return false;
    return use <= 0 || (skin - thinner) * (left / use) > near_scale_;
  }
  static constexpr std::int64_t kAge = 200;

 private:
  static constexpr double kCostRatio = 60;    // B / k, in <d>, as measured fastest
  static constexpr double kNearCostRatio = 2;  // F / k, in <d>, as measured fastest
  static constexpr double kCeiling = 0.5;     // in <d>: thicker never measured faster
  double floor_, ceiling_, scale_, near_scale_;
};

}  // namespace jamdem
