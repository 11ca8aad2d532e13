#include "src/driver.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "src/checkpoint.hpp"
#include "src/contact_set.hpp"
#include "src/engine.hpp"
#include "src/events.hpp"
#include "src/format.hpp"
#include "src/minimiser.hpp"
#include "src/observables.hpp"
#include "src/prepare.hpp"
#include "src/quasistatic.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"
#include "src/signals.hpp"
#include "src/snapshots.hpp"
#include "src/status.hpp"
#include "src/thread_tuner.hpp"

namespace jamdem {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

class Driver::Impl {
 public:
  Impl(const Profile& profile, RunDirectory& run, State& st, SeriesWriter& series, const RunOptions& options)
      : profile_(profile), run_(run), st_(st), series_(series), engine_(profile, st), phases_(phase_plan(profile)),
        snapshots_(run.path(), st.snapshots.count), dt_(phase_dt(profile, st.phase)), solid_(solid_volume(st.particles)),
        diameter_by_id_(diameters_of(st.particles)),
        adapt_threads_(options.adapt_threads), tuner_(omp_get_max_threads()) {
    if (profile.protocol.quasistatic()) minimiser_ = std::make_unique<Minimiser>(profile, st);
    time_passes_ = options.time_passes;
    engine_.time_passes(time_passes_);
  }

  void begin_branch_compression() {
    if (minimiser_) begin_quasistatic_leg();
  }

  void enter(Phase phase) { enter(phases_[static_cast<std::size_t>(phase)]); }
  void enter(const PhasePlan& ph) {
    const Phase phase = ph.phase;
    st_.phase_start_box = st_.box_length(dt_);  // at the time step of the phase before
    st_.phase_start_step = st_.step;
    dt_ = phase_dt(profile_, phase);
    engine_.change_dt(dt_);
    st_.phase = ph.phase;
    st_.strain_rate = ph.rate;
    st_.phase_steps = ph.steps;
    if (phase == Phase::Compression && minimiser_) begin_quasistatic_leg();
    if (phase == Phase::Compression) {
      begin_leg_output();
      run_.log(format("phase compression, leg %lld of %lld (", static_cast<long long>(st_.leg + 1),
                      static_cast<long long>(legs())) +
               describe_leg(leg()) +
               format("): %lld steps from phi = %.4f", static_cast<long long>(ph.steps), phi()));
    } else {
      run_.log(format("phase %s: %lld steps from phi = %.4f", phase_name(phase), static_cast<long long>(ph.steps), phi()));
    }
  }

  // The first leg, after the preparation.
  void enter_first_leg() {
    st_.leg = 0;
    enter(Phase::Compression);
    st_.legs_start_step = st_.phase_start_step;
    st_.legs_start_box = st_.phase_start_box;
  }

  // The next leg, from where the last one ended.
  void enter_next_leg() {
    ++st_.leg;
    enter(leg_plan(profile_, st_.leg, phi_exact()));
  }

  void checkpoint() {
    const auto begin = Clock::now();
    series_.flush(true);  // the series holds every row the checkpoint counts, on disk
    keep_series_copy(run_.path());
    write_checkpoint(run_.path(), st_, profile_.resolved);
    last_checkpoint_step_ = st_.step;
    last_checkpoint_ = Clock::now();
    checkpoint_seconds_ += seconds_since(begin);  // its cost, for the log's last line
    ++checkpoints_;
  }

  RunResult run() {
    install_stop_handlers();
    const auto start = Clock::now();
    const std::int64_t first_step = st_.step;
    start_ = start;
    if (first_step > 0)  // a resume (a branch's new directory has no status yet)
      if (const std::optional<RunStatus> before = read_status(run_.path())) earlier_wall_seconds_ = before->wall_seconds;
    last_checkpoint_ = last_flush_ = last_progress_ = start;
    steps_at_progress_ = first_step;
    RunResult r;
    while (st_.phase != Phase::Done) {
      while (!st_.phase_done()) {
        advance();
        if ((r.stopped_by = stop_requested())) break;
      }
      if (r.stopped_by) break;
      if (st_.phase == Phase::Compression && st_.leg + 1 < legs())
        enter_next_leg();
      else if (st_.phase == Phase::Compression)
        st_.phase = Phase::Done;
      else if (st_.phase == Phase::Relax)
        enter_first_leg();
      else
        enter(static_cast<Phase>(static_cast<int>(st_.phase) + 1));
    }
    const auto closing = Clock::now();
    checkpoint();
    r.closing_checkpoint_seconds = seconds_since(closing);
    r.setup_seconds = engine_.setup_seconds();
    r.steps = st_.step - first_step;
    r.rows = series_.rows();
    // The dynamics' lists and, for quasi-static legs, the minimiser's own.
    r.rebuilds = engine_.neighbours().builds + (minimiser_ ? minimiser_->neighbours().builds : 0);
    if (time_passes_) {
      r.passes = engine_.pass_seconds();
      r.output_seconds = output_seconds_;
      r.checkpoint_seconds = checkpoint_seconds_;
    }
    r.list_entries_per_particle =
        static_cast<double>(engine_.neighbours().entries()) / static_cast<double>(st_.particles.size());
    const NeighbourList& list = engine_.neighbours();
    r.near_filters = list.near_filters;
    std::size_t rows = 0;
    for (std::size_t b = 0; b < list.row_end.size(); ++b) rows += list.row_end[b] - list.block_offset[b];
    r.rows_per_particle = static_cast<double>(rows) / static_cast<double>(st_.particles.size());
    r.skin = list.skin / profile_.scene.mean_diameter;
    r.built_skin = list.built_skin / profile_.scene.mean_diameter;
    r.prefetching_threads = engine_.threads_keeping(&ForcePass::prefetch);
    r.pair_force_threads = engine_.threads_keeping(&ForcePass::pairs);
    r.wall_seconds = seconds_since(start);
    r.particle_steps_per_second =
        static_cast<double>(r.steps) * static_cast<double>(profile_.scene.particles) / r.wall_seconds;
    const std::string sittings =
        earlier_wall_seconds_ > 0 ? " (all sittings: " + format_duration(earlier_wall_seconds_ + r.wall_seconds) + ")" : "";
    if (r.stopped_by)
      run_.log(format("stopped by %s at step %lld after %s%s with a checkpoint; continue with: jamdem resume %s",
                      signal_name(r.stopped_by), static_cast<long long>(st_.step), format_duration(r.wall_seconds).c_str(),
                      sittings.c_str(), run_.path().c_str()));
    else
      run_.log(format("done: %lld steps, %lld rows in %s%s, %.3g particle-steps/s, %lld neighbour rebuilds, "
                      "%lld checkpoints in %.3g s (%.2g%% of the wall time)",
                      static_cast<long long>(st_.step), static_cast<long long>(r.rows), format_duration(r.wall_seconds).c_str(),
                      sittings.c_str(), r.particle_steps_per_second, static_cast<long long>(r.rebuilds),
                      static_cast<long long>(checkpoints_), checkpoint_seconds_,
                      100 * checkpoint_seconds_ / std::max(r.wall_seconds, 1e-9)));
    progress(true);
    return r;
  }

 private:
  double phi_at(std::int64_t step) const { return solid_ / std::pow(st_.box_length_at(step, dt_), 3); }
  double phi() const { return phi_at(st_.step); }
  // phi as a row computes it (src/observables.cpp), to the bit.
  double phi_exact() const {
    const double L = st_.box_length(dt_);
    return solid_ / (L * L * L);
  }
  std::int64_t legs() const { return static_cast<std::int64_t>(profile_.protocol.legs.size()); }
  const Leg& leg() const { return profile_.protocol.legs[static_cast<std::size_t>(st_.leg)]; }
  bool holding() const { return st_.phase == Phase::Compression && st_.strain_rate == 0; }
  // +1 where the leg raises phi, -1 where it lowers it, 0 in a hold.
  // A quasi-static leg's box holds still between its steps: its direction is its target's.
  double phi_direction() const {
    if (minimiser_ && st_.phase == Phase::Compression) {
      const QuasistaticMemory& m = st_.quasistatic;
      return m.target_phi > m.accepted_phi ? 1 : m.target_phi < m.accepted_phi ? -1 : 0;
    }
    return st_.strain_rate < 0 ? 1 : st_.strain_rate > 0 ? -1 : 0;
  }

  // Where the leg's rows and snapshots begin: the phi levels (multiples of
  // output.every_phi from phi_start, in the leg's direction), or in a hold
  // the steps; the first leg also sets the snapshots' reference positions.
  void begin_leg_output() {
    SnapshotMemory& m = st_.snapshots;
    st_.series.next_output_step = st_.step;
    if (st_.leg == 0) {
      st_.series.next_output_phi = next_level(profile_.protocol.phi_start, profile_.output.every_phi);
      m.next_phi = profile_.protocol.phi_start;
      m.previous_step = st_.step;
      const Frame start = frame_of(st_.particles, nullptr);
      for (int a = 0; a < 3; ++a) m.reference[a] = start.position[a];
    } else {
      const double phi = phi_exact();
      st_.series.next_output_phi = next_level(phi, profile_.output.every_phi);
      m.next_phi = phi;  // a snapshot at the leg's first row
    }
  }

  // Is a series row due at `step` of the compression phase? At the first
  // and last step of every leg, at every phi level, and in a hold at steps
  // spaced evenly in log(time): kHoldRowsPerDecade a decade.
  static constexpr double kHoldRowsPerDecade = 20;
  bool output_due(std::int64_t step) const {
    if (st_.phase != Phase::Compression) return false;
    const std::int64_t in_phase = step - st_.phase_start_step;
    if (in_phase == 0 || in_phase == st_.phase_steps - 1) return true;
    if (holding()) return step >= st_.series.next_output_step;
    return phi_direction() * (phi_at(step) - st_.series.next_output_phi) >= 0;
  }
  void schedule_next_row() {
    if (holding()) {
      const std::int64_t in_phase = last_.step - st_.phase_start_step;
      const auto later = static_cast<std::int64_t>(
          std::ceil(static_cast<double>(in_phase) * std::pow(10.0, 1 / kHoldRowsPerDecade)));
      st_.series.next_output_step = st_.phase_start_step + std::max(in_phase + 1, later);
    } else {
      st_.series.next_output_phi = next_level(last_.phi, profile_.output.every_phi);
    }
  }

  // A pressure leg ends at the first row where p has crossed its target
  // (falling to it while phi falls, rising to it while phi rises).
  bool pressure_reached() const {
    if (leg().kind != Leg::Kind::Pressure) return false;
    return phi_direction() < 0 ? last_.pressure <= leg().pressure : last_.pressure >= leg().pressure;
  }

  // The first multiple of `every` from phi_start beyond `phi`, in the
  // direction of the leg.
  double next_level(double phi, double every) const {
    const double sign = phi_direction();
    const double levels = std::floor(sign * (phi - profile_.protocol.phi_start) / every + 1e-9) + 1;
    return profile_.protocol.phi_start + sign * every * levels;
  }

  // The snapshots due at this row (src/snapshots.hpp); sets the event's
  // snapshot indices.
  void take_snapshots(const Frame& frame, Detection& d) {
    const SnapshotSchedule& when = profile_.snapshots;
    SnapshotMemory& m = st_.snapshots;
    const SnapshotRow row{last_.step, last_.time, last_.phi, last_.box_length, last_.pressure, &frame};
    const auto taken_at = [&](std::int64_t step) { return m.count > 0 && m.previous_step == step; };
    if (when.events && d.started) {
      Event& e = st_.events.current;
      const SnapshotRow before{e.start_step, compression_time(profile_, st_, e.start_step), e.phi_start,
                               st_.box_length_at(e.start_step, dt_), e.pressure_before, &st_.events.reference};
      e.snapshot_before = taken_at(e.start_step)
                              ? m.count - 1
                              : snapshots_.write(m, before, st_.particles, "before_event", st_.events.events);
    }
    if (when.events && d.ended)
      d.ended->snapshot_after = snapshots_.write(m, row, st_.particles, "after_event", st_.events.events - 1);
    if (when.every_phi > 0 && !holding() && !st_.events.active &&
        (m.count == 0 || phi_direction() * (row.phi - m.next_phi) >= 0)) {
      if (!taken_at(row.step)) snapshots_.write(m, row, st_.particles, "phi", -1);
      m.next_phi = next_level(row.phi, when.every_phi);
    }
  }

  // Steps at most this many at a time between looks at the clock and signals.
  static constexpr std::int64_t kBlock = 500;

  // One block of steps: up to the next output step (which it measures), the
  // next step-count checkpoint, the end of the phase, or kBlock steps.
  void advance() {
    if (minimiser_ && st_.phase == Phase::Compression)
      advance_quasistatic();
    else
      advance_dynamics();
    housekeeping();
  }

  void advance_dynamics() {
    const Output& o = profile_.output;
    std::int64_t limit = std::min(st_.phase_start_step + st_.phase_steps, st_.step + kBlock);
    if (o.checkpoint_every_steps > 0)
      limit = std::min(limit, (st_.step / o.checkpoint_every_steps + 1) * o.checkpoint_every_steps);
    std::int64_t last = st_.step;
    while (last < limit && !output_due(last)) ++last;
    const bool measure = last < limit;
    const auto block_start = Clock::now();
    const std::int64_t block_steps = measure ? last - st_.step + 1 : limit - st_.step;
    // Overlaps are checked in every phase, not only on rows (mix, fast
    // compression and relax have none): the block that passes a multiple of
    // kOverlapCheck steps measures its last step for it. A measured step
    // costs about six plain ones (N = 1000, one thread): measuring every
    // block cost 1.5% of the stepping (measured), one in ten about 0.15%.
    constexpr std::int64_t kOverlapCheck = 10 * kBlock;
    const bool check = measure || (st_.step + block_steps) / kOverlapCheck != st_.step / kOverlapCheck;
    engine_.run(block_steps, check);
    if (check) engine_.check_overlaps(0.5);
    if (adapt_threads_) adapt_threads(block_steps, seconds_since(block_start));
    const auto output_start = Clock::now();
    try {
      if (measure) {
        last_ = observe(profile_, engine_, st_.series);
        series_.append(last_);
        st_.series.rows = series_.rows();
        schedule_next_row();
        const Frame frame = frame_of(st_.particles, &engine_.velocities());
        bool last_row = last_.step == st_.phase_start_step + st_.phase_steps - 1;
        if (!last_row && pressure_reached()) {
          run_.log(format("leg %lld: p = %.4g has crossed %.4g at phi = %.5f; the leg ends here",
                          static_cast<long long>(st_.leg + 1), last_.pressure, leg().pressure, last_.phi));
          st_.phase_steps = st_.step - st_.phase_start_step;
          last_row = true;
        }
        // A hold has no affine motion (K_a = 0), so no event baseline: its
        // rows are not fed to the detector. Every leg's last row ends an
        // event in progress, truncated.
        Detection d = holding() ? Detection{}
                                : detect_event(st_.events, profile_.events, last_, frame,
                                               diameter_by_id_, profile_.scene.mean_diameter, last_row);
        take_snapshots(frame, d);
        if (d.ended) d.ended->leg = st_.leg;
        if (const std::optional<Event>& event = d.ended) {
          series_.append(*event);
          run_.log(format("event %lld: phi %.5f -> %.5f, peak K %.3g, p %.4g -> %.4g, %lld particles (%.1f%%), "
                          "%lld contacts broken, %lld made%s",
                          static_cast<long long>(st_.events.events), event->phi_start, event->phi_end,
                          event->peak_energy_ratio, event->pressure_before, event->pressure_after,
                          static_cast<long long>(event->participants), 100 * event->participant_fraction,
                          static_cast<long long>(event->contacts_broken), static_cast<long long>(event->contacts_made),
                          event->truncated ? ", truncated by the end of the leg" : ""));
        }
      }
    } catch (const h5::Error& e) {
      throw output_error(e);
    }
    output_seconds_ += seconds_since(output_start);
  }

  h5::Error output_error(const h5::Error& e) const {
    return h5::Error(std::string(e.what()) + ": could not write the run's output (is the disk full or read-only?). "
                     "The last checkpoint and the output up to it are intact: make room, then `jamdem resume " +
                     run_.path().string() + "`");
  }

  // After every block: flushes, checkpoints and the progress line, when due.
  void housekeeping() {
    const Output& o = profile_.output;
    try {
      if (seconds_since(last_flush_) >= o.flush_every_s) {
        const auto start = Clock::now();
        series_.flush();
        last_flush_ = Clock::now();
        output_seconds_ += seconds_since(start);
      }
    } catch (const h5::Error& e) {
      throw output_error(e);
    }
    if ((o.checkpoint_every_s > 0 && seconds_since(last_checkpoint_) >= o.checkpoint_every_s) ||
        (o.checkpoint_every_steps > 0 && st_.step % o.checkpoint_every_steps == 0))
      checkpoint();
    if (seconds_since(last_progress_) >= o.progress_every_s) progress(false);
  }

  // A quasi-static leg begins at the state the last one (or the preparation)
  // left: minimised there first, then strain steps towards its target.
  void begin_quasistatic_leg() {
    QuasistaticMemory& m = st_.quasistatic;
    m.target_phi = leg().phi;
    m.trial_phi = m.accepted_phi = phi_exact();
    m.step_phi = profile_.quasistatic.step_phi;
    m.homing = false;
    m.has_accepted = false;
    st_.strain_rate = 0;  // the box holds still while FIRE minimises
    st_.phase_steps = std::numeric_limits<std::int64_t>::max() / 4;  // until the target: set then
    minimiser_->start();
  }

  // Set the box to volume fraction phi and start minimising there.
  void strain_to(double phi) {
    st_.quasistatic.trial_phi = phi;
    st_.phase_start_box = std::cbrt(solid_ / phi);
    minimiser_->start();
  }

  // One block of FIRE iterations; at a minimised state, its row, the event
  // test, and the next strain step (or the step undone and halved, or the
  // end of the leg).
  void advance_quasistatic() {
    const Quasistatic& q = profile_.quasistatic;
    QuasistaticMemory& m = st_.quasistatic;
    std::int64_t block = std::min(kBlock, q.max_iterations - st_.fire.iterations);
    const std::int64_t every = profile_.output.checkpoint_every_steps;
    if (every > 0) block = std::min(block, (st_.step / every + 1) * every - st_.step);
    const Minimiser::Outcome o = minimiser_->run(block);
    if (!o.converged && st_.fire.iterations < q.max_iterations) return;
    minimiser_->measure();
    const double L = st_.box_length(dt_);
    const MeasuredState measured{st_, minimiser_->contacts(), minimiser_->neighbours(), nullptr, st_.step, L, 1.0};
    SeriesMemory before = st_.series;
    Sample row = observe(profile_, measured, st_.series);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    row.pressure_kinetic = row.kinetic_energy = row.energy_ratio = nan;  // at rest: no K in AQS
    row.affine_kinetic_energy = row.affine_energy_ratio = nan;
    row.minimisation_iterations = st_.fire.iterations;
    row.minimisation_residual = o.residual;
    row.minimisation_converged = o.converged ? 1 : 0;
    const double V = L * L * L, Va = std::pow(m.accepted_box, 3);
    const double dissipated = m.has_accepted ? step_dissipation(m.accepted_pressure, Va, m.accepted_energy,
                                                                row.pressure, V, row.potential_energy)
                                             : 0;
    // Below jamming every step's work relaxes away (the states have E_p = 0
    // to the tolerance): events are counted from a jammed state on, one
    // whose non-rattlers are at least isostatic (C* >= 6).
    const bool event = m.has_accepted && m.accepted_coordination >= kIsostatic &&
                       is_quasistatic_event(dissipated, m.accepted_energy, row.potential_energy, q.dissipation);
    std::vector<double> contacts = contact_pairs(st_.particles, minimiser_->neighbours(), minimiser_->contacts());
    if (m.has_accepted && judge_step(m, event, q) == StepVerdict::Undo) {
      st_.series = before;  // the row is not written
      restore_accepted(m, st_.particles);
      strain_to(next_trial_phi(m.accepted_phi, m.target_phi, m.step_phi));
      return;
    }
    row.bulk_modulus = m.has_accepted && !event ? (row.pressure - m.accepted_pressure) / (-std::log(V / Va)) : nan;
    try {
      last_ = row;
      series_.append(row);
      st_.series.rows = series_.rows();
      if (!o.converged) {
        run_.log(format("the minimisation at phi = %.6f stopped at quasistatic.max_iterations = %lld with max |F| = "
                        "%.3g k_n <d> (the tolerance is %.3g); its row is flagged (minimisation_converged = 0)",
                        row.phi, static_cast<long long>(q.max_iterations), o.residual, q.force_tolerance));
        if (q.stop_unconverged) {
          checkpoint();
          throw std::runtime_error(format("the minimisation at phi = %.6f did not converge within %lld iterations "
                                          "(max |F| = %.3g k_n <d>): raise quasistatic.max_iterations or "
                                          "quasistatic.force_tolerance, or set quasistatic.unconverged = \"continue\"",
                                          row.phi, static_cast<long long>(q.max_iterations), o.residual));
        }
      }
      if (event) catalogue_quasistatic_event(row, dissipated, contact_changes(m.accepted_contacts, contacts));
    } catch (const h5::Error& e) {
      throw output_error(e);
    }
    m.accepted_phi = m.trial_phi;
    remember_accepted(m, st_.particles, st_.step, L, row.pressure, row.potential_energy, row.coordination_nonrattler);
    m.accepted_contacts = std::move(contacts);
    const bool reached = m.accepted_phi == m.target_phi;
    if (reached || pressure_reached()) {
      if (!reached)
        run_.log(format("leg %lld: p = %.4g has crossed %.4g at phi = %.5f; the leg ends here",
                        static_cast<long long>(st_.leg + 1), row.pressure, leg().pressure, row.phi));
      st_.phase_steps = st_.step - st_.phase_start_step;
      return;
    }
    strain_to(next_trial_phi(m.accepted_phi, m.target_phi, m.step_phi));
  }

  // An event between the last accepted state and this one (row).
  void catalogue_quasistatic_event(const Sample& row, double dissipated, std::pair<std::int64_t, std::int64_t> changed) {
    const QuasistaticMemory& m = st_.quasistatic;
    Event e;
    e.start_step = m.accepted_step;
    e.end_step = row.step;
    e.phi_start = m.accepted_phi;
    e.phi_end = row.phi;
    e.peak_energy_ratio = std::numeric_limits<double>::quiet_NaN();
    e.pressure_before = m.accepted_pressure;
    e.pressure_after = row.pressure;
    e.coordination_before = m.accepted_coordination;
    e.coordination_after = row.coordination_nonrattler;
    e.energy_released = dissipated;
    e.contacts_broken = changed.first;
    e.contacts_made = changed.second;
    e.leg = st_.leg;
    std::vector<double> before[3];
    accepted_positions(m, before);
    const Frame after = frame_of(st_.particles, nullptr);
    measure_participants(before, after.position, row.box_length,
                         profile_.events.displacement * profile_.scene.mean_diameter, e);
    series_.append(e);
    ++st_.events.events;
    run_.log(format("event %lld: phi %.6f -> %.6f, p %.4g -> %.4g, released %.3g (%.2g of E_p), %lld particles "
                    "(%.1f%%), %lld contacts broken, %lld made",
                    static_cast<long long>(st_.events.events), e.phi_start, e.phi_end, e.pressure_before,
                    e.pressure_after, dissipated, dissipated / m.accepted_energy,
                    static_cast<long long>(e.participants), 100 * e.participant_fraction,
                    static_cast<long long>(e.contacts_broken), static_cast<long long>(e.contacts_made)));
  }

  // The share of the quasi-static legs' travel in phi done.
  double quasistatic_fraction() const {
    double total = 0, done = 0, phi = profile_.protocol.phi_start;
    for (std::int64_t k = 0; k < legs(); ++k) {
      const double target = profile_.protocol.legs[static_cast<std::size_t>(k)].phi, travel = std::abs(target - phi);
      total += travel;
      if (k < st_.leg) done += travel;
      if (k == st_.leg) done += std::abs(st_.quasistatic.accepted_phi - phi);
      phi = target;
    }
    return total > 0 ? done / total : 1;
  }

  // Windows of at least a second of stepping feed the thread tuner.
  void adapt_threads(std::int64_t steps, double seconds) {
    window_steps_ += steps;
    window_seconds_ += seconds;
    if (window_seconds_ < 1.0) return;
    const int before = tuner_.threads();
    const int after = tuner_.update(static_cast<double>(window_steps_) / window_seconds_);
    if (after != before) omp_set_num_threads(after);
    window_steps_ = 0;
    window_seconds_ = 0;
  }

  void progress(bool final) {
    const double since = seconds_since(last_progress_);
    const double steps_per_s = since > 0 ? static_cast<double>(st_.step - steps_at_progress_) / since : 0;
    RunStatus s;
    s.phase = phase_name(st_.phase);
    s.step = st_.step;
    // A pressure leg that ended before its phi_limit leaves the planned
    // total too high: a finished run says 100%.
    s.total_steps = st_.phase == Phase::Done ? st_.step : planned_steps(profile_, st_, phi());
    // Quasi-static legs: their FIRE iterations so far over the share of
    // their travel in phi done (the planned total is only an estimate).
    if (minimiser_ && st_.phase == Phase::Compression) {
      const double done = quasistatic_fraction();
      if (done > 0)
        s.total_steps = std::max(st_.step, st_.legs_start_step + static_cast<std::int64_t>(
                                                                     static_cast<double>(st_.step - st_.legs_start_step) / done));
    }
    s.phi = phi();
    s.pressure = last_.pressure;
    s.energy_ratio = last_.energy_ratio;
    s.particle_steps_per_second = steps_per_s * static_cast<double>(profile_.scene.particles);
    s.eta_seconds = steps_per_s > 0 ? static_cast<double>(s.total_steps - st_.step) / steps_per_s : 0;
    s.last_checkpoint_step = last_checkpoint_step_;
    s.wall_seconds = earlier_wall_seconds_ + seconds_since(start_);
    s.pid = ::getpid();
    s.updated = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    write_status(run_.path(), s);
    if (!final)
      run_.log(format("[%s%s] step %lld  phi %.5f  p %.4g  K %.3g  %.3g particle-steps/s on %d threads  %.1f%%  ETA %s",
                      s.phase.c_str(),
                      st_.phase == Phase::Compression && legs() > 1
                          ? format(" leg %lld/%lld", static_cast<long long>(st_.leg + 1), static_cast<long long>(legs())).c_str()
                          : "",
                      static_cast<long long>(s.step), s.phi, s.pressure, s.energy_ratio,
                      s.particle_steps_per_second, omp_get_max_threads(),
                      100.0 * static_cast<double>(s.step) / static_cast<double>(s.total_steps),
                      format_duration(s.eta_seconds).c_str()));
    last_progress_ = Clock::now();
    steps_at_progress_ = st_.step;
  }

  const Profile& profile_;
  RunDirectory& run_;
  State& st_;
  SeriesWriter& series_;
  Engine engine_;
  std::unique_ptr<Minimiser> minimiser_;  // quasi-static legs only
  std::vector<PhasePlan> phases_;
  SnapshotWriter snapshots_;
  double dt_, solid_;
  // Fixed after the preparation (growth scales the box in the engine's
  // units, not the diameters): the event detector's contact sets use them.
  const std::vector<double> diameter_by_id_;
  Sample last_{};
  bool adapt_threads_;
  ThreadTuner tuner_;
  std::int64_t window_steps_ = 0;
  double window_seconds_ = 0;
  Clock::time_point last_checkpoint_, last_flush_, last_progress_;
  Clock::time_point start_ = Clock::now();  // of this sitting
  double earlier_wall_seconds_ = 0;          // the earlier sittings' (RunStatus::wall_seconds)
  std::int64_t steps_at_progress_ = 0, last_checkpoint_step_ = -1;
  std::int64_t checkpoints_ = 0;     // written by this process
  double checkpoint_seconds_ = 0;    // and the wall time they took (series flush and copy included)
  double output_seconds_ = 0;        // rows, events, snapshots and flushes
  bool time_passes_ = false;         // RunOptions::time_passes
};

Driver::Driver(const Profile& profile, RunDirectory& run, State& st, SeriesWriter& series, const RunOptions& options)
    : impl_(std::make_unique<Impl>(profile, run, st, series, options)) {}
Driver::~Driver() = default;
void Driver::begin_branch_compression() { impl_->begin_branch_compression(); }
void Driver::enter(Phase phase) { impl_->enter(phase); }
void Driver::enter(const PhasePlan& ph) { impl_->enter(ph); }
void Driver::checkpoint() { impl_->checkpoint(); }
RunResult Driver::run() { return impl_->run(); }

}  // namespace jamdem
