// The figures a control run is judged by, computed from every tick's sample. Errors are
// normalised by the reference's amplitude and given in %.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "ehlc/io/files/records.h"
#include "ehlc/plant/dead_zone.h"

namespace ehlc::io {

struct RunWindow {
  double period_s = 1.0e-3;          ///< control period
  double reference_period_s = 10.0;  ///< one period of the reference
  double amplitude_m = 0.05;         ///< the reference's amplitude, the normalisation
  /// When learning starts, or compensation if that starts later: the halving time counts from here.
  std::uint64_t learn_from_tick = 0;
  bool learning = false;           ///< whether learning runs at all
  std::uint32_t last_periods = 3;  ///< the steady state: the run's last N reference periods
  /// The moving RMS window of the halving time: at most one reference period (longer is
  /// clamped to it), at least one control period.
  double halving_window_s = 2.0;
  plant::DeadZone dead_zone;            ///< the plant's static dead-zone band
  double command_limit_rad_s = 157.08;  ///< the regulator's output limit
  /// > 0: the settled error (ControlMetrics::rms_settled_percent) leaves out this long after
  /// the start of each half reference period, where a move (a step's jump) begins.
  double settle_s = 0.0;
  /// Indirect compensation asked at the measured speed, h*(y_ref, v, y): measure the loop the
  /// compensation closes through v (ControlMetrics::speed_loop).
  bool speed_loop = false;
};

/// The loop indirect compensation closes through h*'s speed input when it is asked at the
/// measured speed: over the steady state, the compensation's slope in v (least squares of
/// omega_comp on v, y_ref, y and a constant) and the plant's (of v on omega and a constant,
/// over the ticks with the pump out of its dead-zone); their product is the loop's gain. Near
/// 1, the compensation is nearly the speed the piston already has: delayed, such a loop is
/// marginal, and extrapolated it rings (docs/paper-method.md).
struct SpeedLoop {
  double compensation_rad_s_per_m_s = 0.0;
  double plant_m_s_per_rad_s = 0.0;
  double gain = 0.0;
};

struct ControlMetrics {
  double rms_percent = 0.0;       ///< RMS of y_ref - y over the whole run
  double rms_last_percent = 0.0;  ///< ... over the last N periods (the steady state)
  double max_last_percent = 0.0;  ///< max |y_ref - y| over the last N periods
  double max_percent = 0.0;       ///< ... over the whole run
  /// Over the last full reference period that ends before learn_from_tick; 0 when there is
  /// none (learning from within the first period, or no learning).
  double rms_before_learning_percent = 0.0;
  /// How soon the error halves, resolved to one control period: (t - s) * period_s for the
  /// first tick t with t - W >= s (s = learn_from_tick, W = halving_window_s in ticks) at
  /// which the error's RMS over the window [t - W, t) is at most half the RMS over the
  /// baseline window [b - W, b) at the same phase of the reference, b = t - k * P (P the
  /// reference period in ticks) for the smallest whole k with b <= s. The error is periodic
  /// with the reference, so the same phase, not the period's RMS, is the fair comparison
  /// for a window shorter than a period. A t whose baseline window would begin before tick 0
  /// (only when learning starts within the first period) or has zero error is skipped. At
  /// least W. Empty when it never halves, or when s < W (no baseline window at all).
  std::optional<double> time_to_halve_s;
  /// RMS error over the first reference period after learn_from_tick: how far the error has
  /// fallen one period in (0 when the run ends sooner, or without a baseline).
  double rms_first_period_after_percent = 0.0;
  double dead_zone_fraction = 0.0;  ///< share of ticks with the pump speed inside the dead-zone
  /// RMS of the pump speed about its 100 ms centred moving mean over the last N periods: the
  /// oscillation that the reference (0.1 Hz) does not explain; large when the loop rings.
  double omega_oscillation_rad_s = 0.0;
  /// Share of the last N periods' ticks with the command at the motor's speed limit.
  double saturation_fraction = 0.0;
  /// The steady state's RMS error over its ticks at the command limit, and over the others
  /// (0 where there are none): what saturation costs, apart from the rest.
  double rms_saturated_percent = 0.0;
  double rms_unsaturated_percent = 0.0;
  /// The error envelope's growth over the steady state: the largest |y_ref - y| of its last
  /// reference period over that of its first (1 with fewer than two periods in it).
  double error_growth = 1.0;
  /// Over the steady state: the command's swings from beyond +half its limit to beyond -half
  /// (or back), and the reference's reversals of direction. A loop that follows its reference
  /// reverses its command about as often as the reference reverses; a limit cycle through the
  /// limits, many times more often.
  std::uint64_t command_reversals = 0;
  std::uint64_t reference_reversals = 0;
  std::vector<double> period_rms_percent;  ///< RMS error of each full reference period
  /// With RunWindow::settle_s: the steady state's RMS error over its ticks at least settle_s
  /// after the start of their half period (a step scored once it has settled); else empty.
  std::optional<double> rms_settled_percent;
  /// With RunWindow::speed_loop, where both slopes are defined (a compensation that moves, a
  /// pump out of its dead-zone); else empty.
  std::optional<SpeedLoop> speed_loop;

  /// At capacity: the command sits at the motor's speed limit more than kSaturatedFraction of
  /// the steady state. Not a fault by itself: a loop at capacity may track.
  [[nodiscard]] bool saturated() const noexcept;
  /// The loop rings, cycles or diverges in the steady state: the pump speed's oscillation about
  /// its 100 ms moving mean at least kUnstableOscillation; or the command reversing across half
  /// its limit more than kUnstableReversals times as often as the reference reverses (and twice
  /// more); or the error envelope growing by more than kUnstableGrowth while above
  /// kUnstableGrowthFloor of the amplitude. Saturation alone (a command pinned at the limit
  /// while the reference goes one way) raises none of them.
  [[nodiscard]] bool unstable() const noexcept;
};

inline constexpr double kUnstableOscillation = 5.0;     ///< rad/s
inline constexpr double kUnstableGrowth = 1.5;          ///< the envelope's last over first period
inline constexpr std::uint64_t kUnstableReversals = 2;  ///< command reversals per reference reversal
inline constexpr double kUnstableGrowthFloor = 10.0;    ///< % of the amplitude
inline constexpr double kSaturatedFraction = 0.01;

/// The steady-state window is the last min(N, whole periods in the run) periods, or the whole
/// run when it is shorter than one period. samples[i] must be tick i. Throws
/// std::invalid_argument for no samples.
ControlMetrics compute_metrics(const std::vector<CompensationRecord>& samples, const RunWindow& window);

}  // namespace ehlc::io
