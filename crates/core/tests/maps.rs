//! `springsat::maps`: every cell equal to the serial calls of `radial` / `along_track` /
//! `orbit_normal` and `stability` (values and errors), on 1 and 2 threads and rayon's
//! global pool; `exists` against `radial_threshold`; the interrupt and the shared settings.

mod common;

use common::paper::R1;
use std::sync::atomic::AtomicBool;

use springsat::maps::{Cell, CellStatus, CellValues, MapOptions, stability_cells};
use springsat::{
    Equilibrium, EquilibriumKind, Error, Params, along_track, orbit_normal, radial,
    radial_threshold, stability,
};

/// The serial calls a cell stands for.
fn serial(
    family: EquilibriumKind,
    p: &Params,
    at: f64,
) -> Result<(Equilibrium, springsat::Stability), Error> {
    let eq = match family {
        EquilibriumKind::Radial => radial(p, at),
        EquilibriumKind::AlongTrack => along_track(p, at),
        EquilibriumKind::OrbitNormal => orbit_normal(p, at),
    }?;
    let s = stability(p, &eq)?;
    Ok((eq, s))
}

fn same(
    cell: &Result<CellValues, Error>,
    reference: &Result<(Equilibrium, springsat::Stability), Error>,
) {
    match (cell, reference) {
        (Ok(v), Ok((eq, s))) => {
            // Bit for bit (== on f64; none of them is NaN).
            assert_eq!(v.omega, eq.omega());
            assert_eq!(v.separation, eq.separation());
            assert_eq!(v.extension, eq.extension());
            assert_eq!(v.growth_rate, s.growth_rate);
            assert_eq!(v.decay_rate, s.decay_rate);
            assert_eq!(v.n_neutral, s.n_neutral);
            assert_eq!(v.stable, s.stable);
            assert_eq!(v.pitch, s.pitch);
            assert_eq!(v.roll, s.roll);
            assert_eq!(v.stretch, s.stretch);
        }
        (Err(a), Err(b)) => {
            // The same error (by its message: a NaN input makes `==` false).
            assert_eq!(std::mem::discriminant(a), std::mem::discriminant(b));
            assert_eq!(a.to_string(), b.to_string());
        }
        _ => panic!("cell {cell:?} vs serial {reference:?}"),
    }
}

/// A mixed grid: soft to stiff springs (some below the radial threshold), with and without
/// friction, unequal masses, radii from inside the planet to GEO, and one invalid radius.
fn grid() -> Vec<Cell> {
    let mut cells = Vec::new();
    for k in [1e-6, 3e-5, 1e-4, 1e-3, 1e-1, 1e3] {
        for mu in [0.0, 1e-3, 1.0] {
            for at in [6.0e6, 6.6e6, R1, 4.2e7, -1.0] {
                for m2 in [10.0, 3.0] {
                    let params = Params {
                        k,
                        mu,
                        m2,
                        ..Params::default()
                    };
                    cells.push(Cell { params, at });
                }
            }
        }
    }
    cells
}

#[test]
fn every_cell_equals_the_serial_calls_on_any_thread_count() {
    let cells = grid();
    let no = AtomicBool::new(false);
    for family in [EquilibriumKind::Radial, EquilibriumKind::AlongTrack] {
        for threads in [None, Some(1), Some(2)] {
            let out = stability_cells(
                family,
                &cells,
                &MapOptions::default().with_threads(threads),
                &no,
            )
            .unwrap();
            assert_eq!(out.len(), cells.len());
            for (cell, outcome) in cells.iter().zip(&out) {
                let outcome = outcome.as_ref().expect("not interrupted");
                same(outcome, &serial(family, &cell.params, cell.at));
            }
            let statuses: Vec<CellStatus> = out
                .iter()
                .map(|o| CellStatus::of(o.as_ref().unwrap()))
                .collect();
            // The grid has cells of every kind the radial family can give.
            if family == EquilibriumKind::Radial {
                for status in [
                    CellStatus::Exists,
                    CellStatus::NoMember,
                    CellStatus::InvalidParameter,
                ] {
                    assert!(statuses.contains(&status), "{status:?} missing");
                }
            }
        }
    }
    // The orbit-normal family takes the rate.
    let rates: Vec<Cell> = [1e-4, 1.078e-3, 1.2e-3, 0.0, f64::NAN]
        .iter()
        .flat_map(|&at| {
            [1e-3, 0.0].map(|k| Cell {
                params: Params {
                    k,
                    m2: 7.0,
                    ..Params::default()
                },
                at,
            })
        })
        .collect();
    let out = stability_cells(
        EquilibriumKind::OrbitNormal,
        &rates,
        &MapOptions::default().with_threads(2),
        &no,
    )
    .unwrap();
    for (cell, outcome) in rates.iter().zip(&out) {
        same(
            outcome.as_ref().unwrap(),
            &serial(EquilibriumKind::OrbitNormal, &cell.params, cell.at),
        );
    }
    assert!(out.iter().any(|o| o.as_ref().unwrap().is_ok()));
}

#[test]
fn a_radial_motion_exists_exactly_above_the_threshold() {
    for r1 in [6.6e6, R1, 4.2e7] {
        let t = radial_threshold(&Params::default(), r1).unwrap();
        let factors = [0.5, 0.9, 0.999_999, 1.0, 1.000_001, 1.1, 2.0, 1e3];
        let cells: Vec<Cell> = factors
            .iter()
            .map(|f| Cell {
                params: Params {
                    k: t.k * f,
                    ..Params::default()
                },
                at: r1,
            })
            .collect();
        let out = stability_cells(
            EquilibriumKind::Radial,
            &cells,
            &MapOptions::default(),
            &AtomicBool::new(false),
        )
        .unwrap();
        for (f, outcome) in factors.iter().zip(&out) {
            let status = CellStatus::of(outcome.as_ref().unwrap());
            let expected = if *f > 1.0 {
                CellStatus::Exists
            } else {
                CellStatus::NoMember
            };
            assert_eq!(status, expected, "r1 = {r1}, k = {f} k*: {outcome:?}");
        }
    }
}

#[test]
fn an_interrupt_skips_the_cells_and_bad_threads_are_refused() {
    let cells = grid();
    let set = AtomicBool::new(true);
    let out = stability_cells(
        EquilibriumKind::Radial,
        &cells,
        &MapOptions::default().with_threads(2),
        &set,
    )
    .unwrap();
    assert!(out.iter().all(Option::is_none));
    match stability_cells(
        EquilibriumKind::Radial,
        &cells,
        &MapOptions::default().with_threads(0),
        &AtomicBool::new(false),
    ) {
        Err(Error::InvalidSetting { name, .. }) => assert_eq!(name, "threads"),
        other => panic!("{other:?}"),
    }
    assert_eq!(CellStatus::ALL.map(CellStatus::code), [0, 1, 2, 3, 4]);
    assert_eq!(CellStatus::Failed.as_str(), "failed");
    let empty = stability_cells(
        EquilibriumKind::Radial,
        &[],
        &MapOptions::default(),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(empty.is_empty());
}
