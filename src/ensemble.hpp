#pragma once
// `jamdem campaign analyze DIR`: statistics over the runs of a campaign that
// differ only by their seed (an ensemble), from each run's summary.toml and
// event catalogue, written to DIR/ensemble.toml and returned as text.
//
// Per ensemble: mean, standard error of the mean (sample standard deviation
// over sqrt(n)), n and the per-seed values of phi_J (K falls through 1), C*
// at phi_J, phi where C* reaches 6, the first state line's p0 (reduced,
// p0 <d>/k_n), the number of events per unit phi after jamming, and, per
// decade of phi - phi_J, the median B (reduced) and K/K_a of each run; and the
// pooled distributions over all seeds of event size (participant fraction),
// waiting strain (phi from the end of one event to the start of the next)
// and pressure drop (reduced). Runs not yet done are listed and left out.
#include <string>

#include "src/campaign_dir.hpp"

namespace jamdem {

std::string analyze_campaign(const Campaign& c);

}  // namespace jamdem
