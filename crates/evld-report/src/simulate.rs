//! The simulate report: the thesis's figures 18–35 for one run.

use crate::charts::{
    Axes, DrawResult, LegendAt, MapLayer, Series, SeriesStyle, err, line_chart, map_panel, padded,
};
use crate::simulate_data::{SimulateReport, titled};
use crate::style::{FLAG, LIMIT, SERIES, Scale};
use evld_sim::units::shaft_power_kw;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The simulate figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimulateFigure {
    /// Reference and vehicle speed, limited steps marked, with the speed error below.
    Speed,
    /// State of charge and battery energy against time.
    Battery,
    /// Where the cycle's energy went: battery, shaft work, each loss term, wheels.
    Energy,
    /// Applied force against the achievable force.
    Force,
    /// Operating points on the torque–speed plane with the limit line.
    TorqueSpeed,
    /// Battery and motor power against time.
    PowerTime,
    /// Operating points on the power–speed plane with the limit line.
    PowerSpeed,
    /// Efficiency against time.
    EfficiencyTime,
    /// Operating points coloured by efficiency.
    EfficiencyPoints,
    /// Copper and iron losses against time.
    LossesTime,
    /// Operating points coloured by total loss.
    LossPoints,
}

impl SimulateFigure {
    /// All figures, in report order.
    pub const ALL: [Self; 11] = [
        Self::Speed,
        Self::Battery,
        Self::Energy,
        Self::Force,
        Self::TorqueSpeed,
        Self::PowerTime,
        Self::PowerSpeed,
        Self::EfficiencyTime,
        Self::EfficiencyPoints,
        Self::LossesTime,
        Self::LossPoints,
    ];

    /// File name.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Speed => "speed.png",
            Self::Battery => "battery.png",
            Self::Energy => "energy.png",
            Self::Force => "force.png",
            Self::TorqueSpeed => "torque_speed.png",
            Self::PowerTime => "power_time.png",
            Self::PowerSpeed => "power_speed.png",
            Self::EfficiencyTime => "efficiency_time.png",
            Self::EfficiencyPoints => "efficiency_points.png",
            Self::LossesTime => "losses_time.png",
            Self::LossPoints => "loss_points.png",
        }
    }

    /// The caption for `r`: [`SimulateFigure::caption`], and for a run of more steps than a figure draws one for
    /// one ([`crate::thin::MARKERS_DRAWN_ALL`]), what its step markers are.
    pub fn caption_for(self, r: &crate::SimulateReport) -> String {
        let marked = matches!(
            self,
            Self::Speed
                | Self::TorqueSpeed
                | Self::PowerSpeed
                | Self::EfficiencyTime
                | Self::EfficiencyPoints
                | Self::LossPoints
        );
        let steps = r.series.time_s.len();
        if marked && steps > crate::thin::MARKERS_DRAWN_ALL {
            format!(
                "{} The run's {steps} steps are drawn as one marker per marker-sized cell (the last of each): the figure shows what all of them show at its resolution; trace.csv holds every step.",
                self.caption()
            )
        } else {
            self.caption().to_owned()
        }
    }

    /// Caption: what the figure shows.
    pub fn caption(self) -> &'static str {
        match self {
            Self::Speed => {
                "Speed tracking; red marks are steps where the motor could not give the demanded force. Below: the speed error v_ref − v with the ±2 km/h trace-miss band."
            }
            Self::Battery => {
                "The battery's state of charge and the energy drawn from it since the start (negative: regenerated more than drawn)."
            }
            Self::Energy => {
                "Where the cycle's energy went (sums over the trace, values beside the bars): the battery's energy drawn is the net plus what braking returned; the net is the motor's net shaft work plus each loss term; the motor's losses by quadrant (motoring, generating, at no power); the shaft's work by direction; the transmission's loss (shaft work beyond the wheels' while driving, wheel work beyond the shaft's while braking); the wheels' work while driving and braking."
            }
            Self::Force => "Applied tractive force and what the motor can give at the current speed.",
            Self::TorqueSpeed => {
                "Operating points over the motor's iso-efficiency map (the losses the run used), inside the envelope in both quadrants (motoring above, braking below), with the limit lines; each dot's area is the time spent near it; red: steps where the motor could not give the demanded force."
            }
            Self::PowerTime => {
                "Battery power (motor power plus losses) drawn over the motor's mechanical power; below, their difference: the motor's losses."
            }
            Self::PowerSpeed => {
                "Operating points on the power–speed plane with the envelope's power T_max·ω, the limit the run used, in both directions; with `--thesis`, also its limit line (constant torque, then constant power: the thesis's idealisation), which the envelope can exceed."
            }
            Self::EfficiencyTime => {
                "Motor efficiency against time where power flows; grey at 0 %: braking steps whose loss exceeds the braking power, so nothing reaches the battery."
            }
            Self::EfficiencyPoints => "Operating points coloured by motor efficiency.",
            Self::LossesTime => {
                "Copper and iron losses against time, with their total; a map's own losses are not split into terms and show as their total alone."
            }
            Self::LossPoints => "Operating points coloured by total motor loss.",
        }
    }

    /// Draw on any backend.
    pub fn draw<DB: DrawingBackend>(self, root: &DrawingArea<DB, Shift>, r: &SimulateReport) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let s = &r.series;
        let t = &s.time_s;
        // A time series spans the width: headroom above it for the legend, which goes to
        // the corner the lines cover least.
        let time_axes = |title: &str, y_label: &str, ys: &[&[f64]]| {
            let (lo, hi) = padded(ys.iter().flat_map(|v| v.iter().copied()));
            Axes {
                title: title.to_owned(),
                x_label: "time [s]".to_owned(),
                y_label: y_label.to_owned(),
                x: (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0)),
                y: (lo, hi + 0.22 * (hi - lo)),
                legend: LegendAt::Auto,
                y_counts: false,
            }
        };
        let line = |label: &str, ys: &[f64], color: RGBColor, width: u32| Series {
            label: label.to_owned(),
            points: t.iter().copied().zip(ys.iter().copied()).collect(),
            color,
            style: SeriesStyle::Line(width),
        };
        match self {
            Self::Speed => {
                let axes = time_axes(
                    &titled("Speed tracking", r),
                    "speed [km/h]",
                    &[&s.reference_kmh, &s.speed_kmh],
                );
                let flagged: Vec<(f64, f64)> = t
                    .iter()
                    .zip(&s.speed_kmh)
                    .zip(&s.limit_flag)
                    .filter(|(_, f)| **f != 0)
                    .map(|((&x, &v), _)| (x, v))
                    .collect();
                let (_, h) = root.dim_in_pixel();
                let (top, bottom) = root.split_vertically(h * 64 / 100);
                line_chart(
                    &top,
                    &axes,
                    &[
                        line("reference", &s.reference_kmh, SERIES[0], 3),
                        line("vehicle", &s.speed_kmh, SERIES[1], 2),
                        Series {
                            label: "motor at its limit".into(),
                            points: flagged,
                            color: FLAG,
                            style: SeriesStyle::Points(4),
                        },
                    ],
                )?;
                let band: Vec<f64> = vec![2.0; t.len()];
                let minus_band: Vec<f64> = vec![-2.0; t.len()];
                // A short panel: its title says what the lines are, no legend covers them.
                let (lo, hi) = padded(
                    [&s.speed_error_kmh[..], &band, &minus_band].iter().flat_map(|v| v.iter().copied()),
                );
                let error_axes = Axes {
                    title: "Speed error v_ref − v (green) and the ±2 km/h trace-miss band (black)".to_owned(),
                    y: (lo, hi),
                    ..time_axes("", "v_ref − v [km/h]", &[&s.speed_error_kmh])
                };
                line_chart(
                    &bottom,
                    &error_axes,
                    &[
                        line("", &band, LIMIT, 1),
                        line("", &minus_band, LIMIT, 1),
                        line("", &s.speed_error_kmh, SERIES[2], 2),
                    ],
                )
            }
            Self::Battery => {
                let (_, h) = root.dim_in_pixel();
                let (top, bottom) = root.split_vertically(h / 2);
                line_chart(
                    &top,
                    &time_axes(&titled("State of charge", r), "state of charge [%]", &[&s.soc_pct]),
                    &[line("state of charge", &s.soc_pct, SERIES[0], 3)],
                )?;
                line_chart(
                    &bottom,
                    &time_axes("Battery energy", "energy drawn [Wh]", &[&s.battery_energy_wh]),
                    &[line("battery energy", &s.battery_energy_wh, SERIES[1], 3)],
                )
            }
            Self::Force => {
                let braking: Vec<f64> = s.braking_limit_n.iter().map(|b| -b).collect();
                let mut axes = time_axes(
                    &titled("Tractive force", r),
                    "force [N]",
                    &[&s.applied_force_n, &s.traction_limit_n, &braking],
                );
                // Headroom above the traction limit for the legend.
                axes.y.1 += 0.3 * (axes.y.1 - axes.y.0);
                axes.legend = LegendAt::UpperRight;
                line_chart(
                    root,
                    &axes,
                    &[
                        line("traction limit", &s.traction_limit_n, LIMIT, 2),
                        line("braking limit", &braking, RGBColor(120, 120, 120), 2),
                        line("applied", &s.applied_force_n, SERIES[0], 2),
                    ],
                )
            }
            Self::TorqueSpeed => {
                let axes = Axes {
                    title: titled("Operating points: torque–speed", r),
                    x_label: "shaft speed [rpm]".into(),
                    y_label: "torque [N·m]".into(),
                    // The whole envelope is in the frame, both quadrants.
                    x: padded(
                        s.shaft_rpm
                            .iter()
                            .copied()
                            .chain(r.torque_limit.iter().map(|p| p.0))
                            .chain(r.envelope.iter().map(|p| p.0)),
                    ),
                    y: padded(
                        s.torque_nm
                            .iter()
                            .copied()
                            .chain(r.torque_limit.iter().flat_map(|p| [p.1, -p.1]))
                            .chain(r.envelope.iter().flat_map(|p| [p.1, -p.1])),
                    ),
                    legend: LegendAt::UpperRight,
                    y_counts: false,
                };
                if r.efficiency_field.is_drawable() {
                    return crate::simulate_extra::torque_speed_map(root, r, &axes);
                }
                let mirrored: Vec<(f64, f64)> = r.torque_limit.iter().map(|&(n, tq)| (n, -tq)).collect();
                line_chart(
                    root,
                    &axes,
                    &[
                        Series {
                            label: "limit line".into(),
                            points: r.torque_limit.clone(),
                            color: LIMIT,
                            style: SeriesStyle::Line(3),
                        },
                        Series {
                            label: String::new(),
                            points: mirrored,
                            color: LIMIT,
                            style: SeriesStyle::Line(3),
                        },
                        Series {
                            label: "envelope (both quadrants)".into(),
                            points: r.envelope.clone(),
                            color: SERIES[1],
                            style: SeriesStyle::Dashed,
                        },
                        Series {
                            label: String::new(),
                            points: r.envelope.iter().map(|&(n, tq)| (n, -tq)).collect(),
                            color: SERIES[1],
                            style: SeriesStyle::Dashed,
                        },
                        Series {
                            label: "operating points".into(),
                            points: s.shaft_rpm.iter().copied().zip(s.torque_nm.iter().copied()).collect(),
                            color: SERIES[0],
                            style: SeriesStyle::Points(4),
                        },
                    ],
                )
            }
            Self::PowerTime => {
                let axes =
                    time_axes(&titled("Power", r), "power [kW]", &[&s.battery_power_kw, &s.motor_power_kw]);
                let (_, h) = root.dim_in_pixel();
                let (top, bottom) = root.split_vertically(h * 64 / 100);
                line_chart(
                    &top,
                    &axes,
                    &[
                        line("motor (mechanical)", &s.motor_power_kw, SERIES[0], 3),
                        line("battery", &s.battery_power_kw, SERIES[1], 2),
                    ],
                )?;
                let loss_kw: Vec<f64> = s.total_loss_w.iter().map(|w| w / 1000.0).collect();
                line_chart(
                    &bottom,
                    &Axes { title: "Motor losses".into(), ..time_axes("", "loss [kW]", &[&loss_kw]) },
                    &[line("battery − motor = losses", &loss_kw, SERIES[2], 2)],
                )
            }
            Self::Energy => crate::simulate_extra::energy_chart(root, r),
            Self::PowerSpeed => {
                let mut axes = Axes {
                    title: titled("Operating points: power–speed", r),
                    x_label: "shaft speed [rpm]".into(),
                    y_label: "motor power [kW]".into(),
                    x: padded(
                        s.shaft_rpm
                            .iter()
                            .copied()
                            .chain(r.power_limit.iter().map(|p| p.0))
                            .chain(r.envelope.iter().map(|e| e.0)),
                    ),
                    y: padded(
                        s.motor_power_kw
                            .iter()
                            .copied()
                            .chain(r.power_limit.iter().flat_map(|p| [p.1, -p.1])),
                    ),
                    legend: LegendAt::UpperRight,
                    y_counts: false,
                };
                let mirrored: Vec<(f64, f64)> = r.power_limit.iter().map(|&(n, p)| (n, -p)).collect();
                let mut crowd: Vec<(f64, f64)> =
                    s.shaft_rpm.iter().copied().zip(s.motor_power_kw.iter().copied()).collect();
                crowd.extend(crate::charts::along(&r.power_limit));
                crowd.extend(crate::charts::along(&mirrored));
                // A little headroom above the data for the legend (the axis still ends near the
                // envelope's power).
                axes.y.1 += 0.12 * (axes.y.1 - axes.y.0);
                // The corner whose legend-sized box (a third of the width, a sixth of the height)
                // covers the fewest drawn points and line samples.
                let (x, y) = (axes.x, axes.y);
                let covered = |at: LegendAt| {
                    let (left, low) = match at {
                        LegendAt::UpperLeft => (true, false),
                        LegendAt::LowerRight => (false, true),
                        LegendAt::LowerLeft => (true, true),
                        _ => (false, false),
                    };
                    crowd
                        .iter()
                        .filter(|&&(px, py)| {
                            let (u, v) = ((px - x.0) / (x.1 - x.0), (py - y.0) / (y.1 - y.0));
                            (if left { u <= 0.34 } else { u >= 0.66 })
                                && (if low { v <= 0.17 } else { v >= 0.83 })
                        })
                        .count()
                };
                axes.legend =
                    [LegendAt::UpperRight, LegendAt::UpperLeft, LegendAt::LowerRight, LegendAt::LowerLeft]
                        .into_iter()
                        .min_by_key(|&at| covered(at))
                        .unwrap_or(LegendAt::UpperRight);
                // The envelope's power, T_max(n)·ω: the limit the run used (the limit line is
                // its idealisation, constant torque then constant power, which the envelope
                // can exceed).
                let envelope_kw: Vec<(f64, f64)> = crate::charts::along(&r.envelope)
                    .into_iter()
                    .map(|(n, t)| (n, shaft_power_kw(t, n)))
                    .collect();
                let mut envelope_kw = envelope_kw;
                envelope_kw.sort_by(|a, b| a.0.total_cmp(&b.0));
                let envelope_below: Vec<(f64, f64)> = envelope_kw.iter().map(|&(n, p)| (n, -p)).collect();
                // The limit line is drawn where it is not the envelope's power (`--thesis`'s
                // idealisation); in physics mode it is that power, one limit with one entry.
                let drawn = crate::envelope::DrawnEnvelope::new(&r.envelope);
                let envelope_power_at = |n: f64| shaft_power_kw(drawn.torque_at(n), n);
                let limit_is_envelope = r
                    .power_limit
                    .iter()
                    .all(|&(n, p)| (p - envelope_power_at(n)).abs() <= 1e-6 * p.abs().max(1.0) || p == 0.0);
                let limit_series = [
                    Series {
                        label: "limit line".into(),
                        points: r.power_limit.clone(),
                        color: LIMIT,
                        style: SeriesStyle::Line(3),
                    },
                    Series {
                        label: String::new(),
                        points: mirrored,
                        color: LIMIT,
                        style: SeriesStyle::Line(3),
                    },
                ];
                let mut series = vec![
                    Series {
                        label: "envelope power (the limit used)".into(),
                        points: envelope_kw,
                        color: FLAG,
                        style: SeriesStyle::Dashed,
                    },
                    Series {
                        label: String::new(),
                        points: envelope_below,
                        color: FLAG,
                        style: SeriesStyle::Dashed,
                    },
                ];
                if !limit_is_envelope {
                    series.extend(limit_series);
                }
                series.push(Series {
                    label: "operating points".into(),
                    points: s.shaft_rpm.iter().copied().zip(s.motor_power_kw.iter().copied()).collect(),
                    color: SERIES[0],
                    style: SeriesStyle::Points(4),
                });
                line_chart(root, &axes, &series)
            }
            Self::EfficiencyTime => {
                let pts: Vec<(f64, f64)> =
                    t.iter().zip(&s.efficiency_pct).filter_map(|(&x, e)| e.map(|e| (x, e))).collect();
                // Exactly 0 %: braking where the loss exceeds the braking power, so nothing
                // reaches the battery — shown apart, with its reason.
                let zero: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1 <= 0.0).collect();
                let pts: Vec<(f64, f64)> = pts.into_iter().filter(|p| p.1 > 0.0).collect();
                let axes = Axes {
                    title: titled("Motor efficiency", r),
                    x_label: "time [s]".into(),
                    y_label: "efficiency [%]".into(),
                    x: (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(1.0)),
                    y: (0.0, 100.0),
                    legend: LegendAt::LowerRight,
                    y_counts: false,
                };
                line_chart(
                    root,
                    &axes,
                    &[
                        Series {
                            label: "efficiency".into(),
                            points: pts,
                            color: SERIES[2],
                            style: SeriesStyle::Points(3),
                        },
                        Series {
                            label: if zero.is_empty() {
                                String::new()
                            } else {
                                format!("0 %: the loss ate the braking power ({} steps)", zero.len())
                            },
                            points: zero,
                            color: RGBColor(150, 150, 150),
                            style: SeriesStyle::Points(3),
                        },
                    ],
                )
            }
            Self::EfficiencyPoints => {
                let pts: Vec<(f64, f64, f64)> = s
                    .shaft_rpm
                    .iter()
                    .zip(&s.torque_nm)
                    .zip(&s.efficiency_pct)
                    .filter_map(|((&n, &tq), e)| e.map(|e| (n, tq, e)))
                    .collect();
                operating_map(root, r, "Efficiency at the operating points", &pts, "efficiency [%]")
            }
            // Losses not split into terms (a map's, a fitted model's) are one line.
            Self::LossesTime if !r.losses_split => {
                let axes =
                    time_axes(&titled("Motor loss (total; not split)", r), "loss [W]", &[&s.total_loss_w]);
                line_chart(root, &axes, &[line("total loss", &s.total_loss_w, LIMIT, 2)])
            }
            Self::LossesTime => {
                let axes = time_axes(
                    &titled("Motor losses", r),
                    "loss [W]",
                    &[&s.copper_loss_w, &s.iron_loss_w, &s.total_loss_w],
                );
                line_chart(
                    root,
                    &axes,
                    &[
                        line("total", &s.total_loss_w, LIMIT, 1),
                        line("copper K_T·T²", &s.copper_loss_w, SERIES[1], 2),
                        line("iron K_I·ω", &s.iron_loss_w, SERIES[0], 2),
                    ],
                )
            }
            Self::LossPoints => {
                let pts: Vec<(f64, f64, f64)> = s
                    .shaft_rpm
                    .iter()
                    .zip(&s.torque_nm)
                    .zip(&s.total_loss_w)
                    .map(|((&n, &tq), &l)| (n, tq, l))
                    .collect();
                operating_map(root, r, "Total loss at the operating points", &pts, "loss [W]")
            }
        }
    }
}

fn operating_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &SimulateReport,
    title: &str,
    pts: &[(f64, f64, f64)],
    bar: &str,
) -> DrawResult {
    let axes = Axes {
        title: titled(title, r),
        x_label: "shaft speed [rpm]".into(),
        y_label: "torque [N·m]".into(),
        x: padded(pts.iter().map(|p| p.0).chain(r.torque_limit.iter().map(|p| p.0))),
        y: padded(pts.iter().map(|p| p.1).chain(r.torque_limit.iter().flat_map(|p| [p.1, -p.1]))),
        legend: LegendAt::UpperRight,
        y_counts: false,
    };
    let mirrored: Vec<(f64, f64)> = r.torque_limit.iter().map(|&(n, tq)| (n, -tq)).collect();
    let ov = [
        Series {
            label: "limit line".into(),
            points: r.torque_limit.clone(),
            color: LIMIT,
            style: SeriesStyle::Line(3),
        },
        Series { label: String::new(), points: mirrored, color: LIMIT, style: SeriesStyle::Line(3) },
    ];
    let layer = MapLayer {
        points: pts,
        point_radius: 5,
        scale: Scale::Sequential,
        range: Scale::Sequential.range(pts.iter().map(|p| p.2)),
        overlays: &ov,
    };
    map_panel(root, &axes, &layer, bar)
}
