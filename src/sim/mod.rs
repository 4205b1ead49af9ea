//! The simulated hexapod microrobot on rapier3d (paper §III, design.md §3).
//!
//! | file | owns |
//! |---|---|
//! | [`robot`] | model constants ([`RobotModel`], each with its reason) and the multibody |
//! | [`terrain`] | ground, incline (gravity rotated; uphill = +x), maze walls |
//! | [`world`] | the rapier world: build, settle, clone, step, motor work |
//! | [`metrics`] | trial metrics in real-robot units (table there), trajectories |
//! | [`trial`] | [`Hexapod`] (settled world cloned per trial), [`simulate`], [`simulate_sequence`] |
//! | [`transition`] | what the legs do between chained primitives: re-centre and rest ([`Transition`]) |
//! | [`profile`] | a hand-written walking profile (CPG-free checks) |
//! | [`evaluator`] | [`HexapodEvaluator`], the `eval::Evaluator` of the built-in robot |
//! | [`convergence`] | the step-size convergence cases and tolerances (issue 11) |
//!
//! # The model and why
//!
//! ×100 scale, 7 rigid bodies: the chassis and one body per leg, each leg a point mass that
//! never rotates (rapier's `LockedAxes::ROTATION_LOCKED`) on one rapier impulse joint with
//! translations only, driven by rapier's implicit force-based joint motors (`set_motor`,
//! set-points rate-limited 3 m/s extending / 10 m/s retracting, aimed per
//! [`world::aim_lead`]; vertical kp 5e4 N/m and horizontal kd 500 N·s/m, both chosen for
//! step-size convergence, below). Besides the vertical and horizontal
//! DOFs, the front and back legs have a passive lateral spring (2e4 N/m, 2e3 N·s/m, a motor
//! with a fixed zero set-point). It is what makes turning physical: a yawing body needs its
//! stance feet to move sideways by `x_hip × Δyaw`; without the spring the only way is foot
//! slip, which rapier resolves differently at each dt.
//!
//! Rotation-locked legs (issue 11, unreleased). Until this change each leg body had the
//! chassis's orientation, held by a generic joint that locked the three relative rotations:
//! six rows per leg (three angular, three linear), and the joints were about 45 % of a
//! trial's instructions (building and solving them; the six share the chassis, so rapier
//! solves them one lane at a time). A leg is a foot sphere whose orientation changes nothing
//! in contact, so the leg body now cannot rotate at all and its joint has only the three
//! translation rows. What a rotation lock did physically, carry the moment of the foot's
//! forces to the chassis, is kept by putting both joint frames at the foot's lowest point
//! (`robot::leg_joint`): rapier applies a free axis's force to the chassis at that point, so
//! the lever arm is the one a rigid leg gives. What is dropped is the leg's own rotational
//! inertia (a 5-kg ball of 3 cm radius, 0.002 kg·m² against the chassis's tens) and the lever
//! of its weight and inertial force, which now act at the contact point rather than 3 cm
//! above it. Measured (same build, the old and new model side by side on one sitting):
//! - callgrind, `convergence --time 3` (three 1-s, 53-rad/s tripod trials with setup):
//!   235.4 M instructions → 189.8 M (−19 %);
//! - `convergence --time 100`, three interleaved pairs: medians 7.88 / 8.29 / 8.21 ms →
//!   6.25 / 6.30 / 6.23 ms a 1-s trial (−23 %);
//! - `cargo bench --bench sim` on the new model before the friction setting (which adds 0.4 %
//!   of the instructions; the LTO build, the same sitting):
//!   `trial_1s_dt480x2` 6.52 ms, `trial_1s_fast_tripod_dt480x2` 6.40 ms, at 1/240 × 2
//!   3.67 ms, `trials_1s_on_2_threads_x8` 28.8 ms (278 trials/s on two threads; criterion put
//!   it 33 % below its stored baseline of the previous model).
//! - Convergence, full table at 1/480 × 2, `--average 2`: 5 of 64 fail, as before, but
//!   every failure is now at a box corner: at every centre, best and found point err/tol is
//!   at most 0.80 (was up to 1.17, four-two's best-wave point, and 1.01, free's best walk),
//!   and the reduced set of tests/sim_robot.rs passes pointwise, so that test runs (it was
//!   ignored). With friction solved in the stabilisation pass as well (below, adopted with
//!   it), 3 of 64 fail.
//! - The trial metrics at the 53-rad/s tripod point: 1.548 cm/s against 1.518, on its feet
//!   throughout (every test of tests/sim_robot.rs holds).
//!
//! Contact recycling off (the same change). rapier reuses a contact pair's points without
//! recomputing them while the pair's relative pose drifts less than 5 cm (its default
//! `normalized_contact_recycle_distance` for a 1-m length unit), as much as a leg's vertical
//! travel. With the rotation-locked legs that left a stepping foot's contact distance stale,
//! and the feet-down reading fell to about one foot on average (supported 0.37 of a trial
//! instead of 1.0). Recomputing every pair every step costs 7 % of the instructions
//! (176.9 M → 189.8 M above); on the previous model it moved results in their last digits
//! only (1.023 → 1.024 cm/s at 4 Hz) and 6 of 64 convergence cases failed instead of 5.
//!
//! Impulse joints, not a multibody (issue 11, unreleased). The legs were links of one
//! reduced-coordinate multibody (22 DOFs) until the convergence study below: that model spent
//! about two thirds of each step in rapier's multibody solver (the 22 × 22 mass matrix and
//! one LU solve per constraint). With impulse joints the joints are solved with the contacts
//! by the same PGS/TGS solver: 3.7 ms per 1-s trial at 1/240 × 2 and 6.3 ms at 1/480 × 2,
//! against the multibody's 18.8 ms at 1/240 × 2 (medians of 41 trials, side by side in one
//! sitting on a quiet machine; on today's model `cargo bench --bench sim`
//! read 8.7–8.9 ms at 1/480 × 2 and 5.0–5.2 ms at 1/240 × 2, 148–162 trials/s on two
//! threads, before the CPG's closed form: that cut a 1-s, 53-rad/s tripod trial at
//! 1/480 × 2 from 76.6 M to 62.8 M instructions (callgrind) and, side by side on a noisy
//! sitting, from 9.66 to 8.28 ms (medians of five runs of 100 trials; fastest runs 8.19 and
//! 7.06 ms); scaled by that ratio, the bench's 8.7–8.9 ms would be about 7.5 ms. In
//! callgrind the CPG was 18 % of a trial's instructions before, and rapier is 94 % after),
//! with the same
//! convergence behaviour at equal dt (the tables
//! below) and every property of
//! tests/sim_robot.rs kept (walks on its feet, turns, climbs 15°, no NaN, bit-identical).
//! rapier also writes an impulse joint's motor impulses back (`JointMotor::impulse`), which a
//! multibody does not.
//!
//! Stepping: dt 1/480 s, 2 solver substeps ([`Stepping::default`]), chosen once for every
//! experiment: at 1/240 the errors against a quarter step were about twice those at 1/480
//! (full table below), and 1/480 × 2 is the finest step within the 10-ms budget of a 1-s
//! trial (1/960 × 1 costs 9.0 ms, 1/720 × 1 6.9 ms, with more failing cases than 1/480 × 2 at
//! 1/720 × 1 and only 6 fewer at 1/960 × 1; measured on the earlier kp-1e6 motor). On the
//! current motor 1/480 × 2 fails 5 of 64 cases, 1/600 × 2 3 and 1/720 × 2 1 (four-two's
//! 60-rad/s corner speed, 1.18; also the only one at kd 850, 1.28), at 1.19 and 1.43 times the instructions of a 1/480 × 2 trial
//! (callgrind, 79 M per 1-s tripod trial at 1/480 × 2, the same as the earlier motor's; both
//! before the CPG's closed form): about 7.5 and 9.0 ms, not yet timed on a quiet machine. With
//! the closed form, 1/600 × 2 costs 80.1 M instructions (the RK4 CPG's 1/480 × 2: 76.6 M) and
//! still fails 3 of 64; it is not adopted, since curve's 5-s trials would cost about 10 % more
//! than with the RK4 CPG at 1/480 × 2, and curve was 5 min 42 s of its 6-minute budget. Joints have no limit constraints:
//! set-points never leave [0, travel] and the motors hold the legs there.
//!
//! Collision groups: robot colliders only meet terrain colliders. The feet hang 1 cm (sim)
//! outside the chassis walls, inside rapier's 2 cm prediction distance, so every foot had a
//! speculative contact with the chassis each step, and foot–foot pairs were tested too;
//! filtering them cut about 8 % of a trial's CPU time with the multibody (results change in
//! the chaotic way described below, not systematically).
//!
//! # Step-size convergence (issue 11; every case passes)
//!
//! Current model (rotation-locked legs, friction in the stabilisation pass, vertical motor
//! kp 5e4 / kd 700, horizontal kp 2e4 / kd 500, set-points aimed per [`world::aim_lead`],
//! the trapezoidal motor work of `world`, dt 1/480 × 2), `cargo run --release --example
//! convergence -- --average 2` (means of 5 neighbouring points), full table against
//! 1/1920 × 2, found points from the paper re-run on this model (16.8 s): **0 of 64 cases
//! fail**. Worst err/tol per gait: tripod 0.89 (best turn, dy), ripple 0.58 (found walk,
//! dy), wave 0.69 (centre, energy), four-two 0.84 (best wave, dx), free 0.84 (1-rad/s
//! corner, energy). At the found points (the optimizers now go to 36–43 rad/s, not 53–60)
//! the worst is 0.58, and the speed at 1/480 × 2 is within 1.6 % of the reference for the
//! walking gaits (tripod 1.612 vs 1.605 cm/s, four-two 1.136 vs 1.146), curve's turning
//! tripod 0.883 vs 0.884 and the 12° climb +2.0 % (1.044 vs 1.024). The cases the previous
//! model failed: wave (60, π, 1, 1) 0.42 (speed 0.468 vs 0.459), four-two (60, π, 1, 1)
//! 0.11, four-two (60, π, 0.2, 0.2) 0.33 (energy 1230 vs 1251 J).
//!
//! Horizontal kd 500 and the trapezoidal work (issue 11, unreleased). The three cases the
//! previous model failed (below) were both a damping and an energy-measure problem:
//! - On a 5-kg leg the horizontal motor's kd 2e3 relaxes the leg's velocity in m/kd = 2.5 ms,
//!   2.4 solver substeps at 1/480 × 2. rapier's motor is implicit Euler, stable there but
//!   only first-order accurate, and at the fast backward corner, where the horizontal strokes
//!   run with the foot down, that error is the body's speed. At kd 500 (10 ms; the leg's
//!   mode damped at a ratio of 0.79, the vertical motor's 0.70) four-two's (60, π, 1, 1)
//!   corner converges: 0.715 against 0.712 cm/s, 0.11 of its tolerance at worst (was 0.366
//!   against 0.317, 2.43). The corner's gait changed with it (twice as fast): a damping
//!   force of kd times a stroke's 3–10 m/s no longer sits at the 1000-N cap all stroke, so
//!   it no longer out-pulls the stance feet's friction (a reading from the force law, not
//!   measured stroke by stroke).
//! - The energy was the set-point increment times the motor law's force at the step's END:
//!   a one-sided Riemann sum, first order in dt. The trapezoidal mean of the law's force at
//!   the step's start and end is second order where the step resolves the motor's dynamics.
//!   At four-two's (60, π, 0.2, 0.2) corner, at kd 500, the energy read 1152 / 1203 / 1228 /
//!   1239 / 1244 J at 1/480, 1/960, 1/1920, 1/3840 and 1/7680 s (× 2) with the end force,
//!   1230 / 1247 / 1251 / 1251 / 1250 J with the mean.
//!
//! Cost: 192.3 M instructions a 1-s trial against 190.2 M (callgrind, `convergence --time
//! 3`, the previous model's non-LTO release build beside this one's); side by side, medians
//! of `convergence --time 200` over four interleaved pairs, 6.05 / 5.96 / 6.20 / 5.94 ms
//! before and 6.32 / 6.38 / 6.20 / 6.17 ms after (a noisy sitting; the instruction count is
//! the better measure). `cargo bench --bench sim` on this model (LTO, 2026-12-24):
//! `trial_1s_dt480x2` 5.82 ms, `trial_1s_fast_tripod_dt480x2` 5.92 ms, at 1/240 × 2
//! 3.65 ms, `trials_1s_on_2_threads_x8` 24.5 ms (327 trials/s on two threads).
//!
//! Neither alone passes (full table, 1/480 × 2, `--average 2`, the previous re-run's found
//! points, cases failing of 64; measured 2026-12-24):
//!
//! | horizontal kd | end-of-step work | trapezoidal work |
//! |---|---|---|
//! | 2e3 (the previous model) | 3 | 7 (the 60-rad/s, amplitude-0.2 corners' energy, where the kd-2e3 leg is not resolved) |
//! | 1400 | 4 | |
//! | 1000 | 3 | |
//! | 800 | | 2 |
//! | 632 (critical damping) | 2 | 1 (wave's fast backward corner, speed 1.15) |
//! | 600 | 2 | |
//! | 550 | 2 | 1 (four-two's found point, speed 1.24) |
//! | **500** | 1 (four-two (60, π, 0.2, 0.2) energy 1.23) | **0** |
//! | 450 | 2 | 1 (four-two's best-wave point, speed 1.36) |
//! | 400 | 4 | 3 |
//! | 300 | 16 | |
//!
//! kd 500 was taken as the scan's minimum, as the vertical kd was. How much rests on the
//! particular points: at kd 500 with the trapezoidal work, every case's freq shifted by
//! −0.7 rad/s (`--perturb -0.7`) 1 of 64 fails (four-two's found point, dx 1.03), shifted by
//! −3.1 none; 2-s trials (`--seconds 2`, not the criterion) fail 3 (dy of the tripod's turn
//! and of free's best walk, 2.68 and 2.44: 2 s of chaotic drift against the same 0.2-mm
//! floor; the slow tripod's dx), where the previous model failed 15 (every one at the
//! 60-rad/s corners). Other settings measured on this path (previous model, found points of
//! the previous re-run): 1/600 × 2 fails 2, 1/720 × 2 1 (four-two's fast backward corner,
//! 1.69; 1.5 × the cost), 1/480 × 3 3; 2 and 3 internal PGS iterations 4 and 5; 2
//! stabilisation iterations 16; static contact softness 120–1000 Hz at damping ratios 1–10
//! 3 each (wave's and four-two's fast backward corners at 1.22–1.27 and 2.30–2.34); Coulomb
//! friction and contact clustering off identical; no warm start 14; prediction distance
//! 0.002 14; horizontal kp 1e4 and 4e4 3 each; horizontal max force 1500 and 2500 8 and 12.
//!
//! ## The previous model (horizontal kd 2e3, end-of-step work): 3 of 64 failed
//!
//! Rotation-locked legs, friction in the stabilisation pass, vertical motor kp 5e4 / kd 700,
//! set-points aimed per [`world::aim_lead`], dt 1/480 × 2, `--average 2`, full table
//! against 1/1920 × 2, worst err/tol per gait:
//! tripod 0.87 (corner energy), ripple 0.76 (corner energy), wave 1.48 (60-rad/s corner dx),
//! four-two 2.43 (60-rad/s corner dx), free 0.97 (corner energy); 3 of 64 cases fail (37 with
//! the earlier kp 1e6 / kd 1e4 and end-of-step aim). Every centre, best and found point
//! passes, the worst at 0.92 (four-two's centre energy; its found point 0.84, speed).
//!
//! | case | err/tol | why (as far as measured) |
//! |---|---|---|
//! | wave corner (60, π, 1, 1) | 1.48 dx (3.17 vs 2.87 mm) | the fast backward corner, below |
//! | four-two corner (60, π, 0.2, 0.2) | 1.21 energy (1194 vs 1271 J) | −6 % |
//! | four-two corner (60, π, 1, 1) | 2.43 dx (3.66 vs 3.17 mm) | the fast backward corner |
//!
//! Rotation-locked legs without friction in the stabilisation pass (5 of 64): tripod corner
//! (1, −π, 0.2, 0.2) energy 1.04 (3.39 vs 3.22 J), ripple corner (60, π, 1, 1) dx 1.24, wave
//! corner (60, π, 1, 1) speed 1.84, four-two (60, π, 0.2, 0.2) energy 1.23, four-two corner
//! (60, π, 1, 1) dx 2.72; worst elsewhere 0.80.
//!
//! The fast backward corner (60 rad/s, phase π, both amplitudes 1) is where the feet slide: at
//! phase π the horizontal strokes are out of step with the vertical ones, so strokes meant
//! for the air (the 10-m/s return among them) happen with the foot down, and the horizontal
//! motor (its damping alone, kd 2e3 times metres per second of stroke, reaches its 1000-N
//! cap) pulls harder than friction holds (about 400 N on a foot carrying a quarter of the
//! weight); that reading is from the phase and the force caps, not measured stroke by stroke.
//! What was measured is that the feet's friction decides it (friction 2, below). The body's
//! speed is what is left of a friction-limited tug of war. It converges slowly in the step
//! and has no well-defined limit within reach. On the previous model four-two's corner read 0.305, 0.296, 0.285 and
//! 0.279 cm/s at 1/480 × 1, 2, 4 and 8 substeps; 0.296, 0.277, 0.260, 0.254 and 0.247 cm/s at
//! 1/480, 1/960, 1/1920, 1/3840 and 1/7680 (× 2), still moving 3 % over the last halving;
//! without warm starting the same sequence tends to about 0.22. With friction 2 (the feet
//! hold) it converges: 0.208, 0.224, 0.215, 0.210, 0.208. With the horizontal kd at 500 it
//! converges too (0.510, 0.511, 0.497, 0.497, 0.509 cm/s), but the full table then fails 11
//! and the gaits change (not adopted; kd 632, 1000, 1400: 9, 7, 5 failing). Coulomb friction
//! instead of rapier's simplified model, and 4 PGS iterations, left it unchanged to three
//! digits. With the rotation-locked legs (before friction in the stabilisation pass),
//! 1/480 × 3 fails 3 (the wave and four-two fast
//! backward corners, four-two's (60, π, 0.2, 0.2) energy) at the previous model's cost
//! (231.7 M instructions against 235.4 M), 1/600 × 2 fails 4, 1/540 × 2 5, 1/400 × 3 5; the
//! 1/480 × 2 step was kept for the speed.
//!
//! rapier's solver settings on the rotation-locked legs (full table, 1/480 × 2, `--average 2`,
//! measured 2026-12-24 through a throwaway environment override, before the adopted one):
//! `friction_in_bias_pass` fails 3 (wave's fast backward corner 1.48, four-two's 1.21 energy
//! and 2.43 dx; the tripod's 1-rad/s corner and ripple's corner pass) at the same cost
//! (190.6 M instructions against 189.8 M), and is adopted (`World::new`): it solves friction
//! in the stabilisation pass of each substep too; rapier leaves it out by default for tall
//! stacks, which this robot is not. 2 internal PGS iterations fail 3 (200.5 M), 3 iterations
//! 3 (212.1 M), either with friction in the stabilisation pass 4 or 5; joint warm starting,
//! contact damping ratio 1 and contact natural frequency 60 Hz 5 each, the same five as
//! without them.
//!
//! ## The previous (rigid-rotation legs) model's table
//!
//! Worst err/tol per gait: tripod 1.23 (1-rad/s corner energy), ripple 0.78 (corner dx), wave
//! 0.84 (corner dx), four-two 1.83 (60-rad/s corner speed), free 1.01 (best walk dy); 5 of 64
//! cases failed:
//!
//! | case | err/tol | why (as far as measured) |
//! |---|---|---|
//! | tripod corner (1, −π, 0.2, 0.2) | 1.23 energy (3.25 vs 3.06 J) | a 3-J trial: the drop from the settled full extension to amplitude 0.2 is most of it, an impact |
//! | four-two corner (60, π, 0.2, 0.2) | 1.30 energy | −6.5 %; the other four-two 60-rad/s points are within 5 % in energy |
//! | four-two corner (60, π, 1, 1) | 1.83 speed (0.296 vs 0.260 cm/s) | four-two at 60 rad/s walks +6 to +14 % fast at 1/480 at every phase tried |
//! | four-two best wave (60, −1, 1, 1) | 1.17 dx | the same four-two bias |
//! | free best walk (53, −1.3, 1, 1) | 1.01 dy (−0.27 vs −0.07 mm) | chaotic dy (below); 0.8–1.3 over kd 600–850 |
//!
//! That model at 1/480 × 3 substeps failed 4 (four-two's three and the free 60-rad/s
//! corner), at 1/600 × 2 (against 1/2400) 3 (ripple corner dx 1.04, four-two corner energy
//! 1.05 and speed 1.30). Pointwise (`--average 0`), the reduced set of tests/sim_robot.rs failed
//! only free best walk dy (−0.32 vs −0.07 mm).
//!
//! What fixed most of it, both on the full table (1/480 × 2 vs 1/1920 × 2, `--average 2`,
//! cases failing of 64, in brackets those failing on speed, dx, dy or heading):
//!
//! | model | failing |
//! |---|---|
//! | earlier default: vertical kp 1e6 / kd 1e4, set-point aimed at the step's end | 37 (29) |
//! | + rates extend 2 / retract 3 m/s | 56 (31) |
//! | + rates 2 / 3 and horizontal 1e4 / 1e3 | 51 (28) |
//! | + `horizontal_max_force` 5000 | 59 (34) |
//! | vertical 2e5 / 2e3 | 31 (25) |
//! | vertical 2e5 / 2e3, horizontal 1e4 / 1e3 | 25 (22) |
//! | vertical 2e5 / 2e3, `vertical_max_force` 4000 / 1e4 | 36 (31) / 42 (36) |
//! | vertical 2e5 / 2e3, rates 2 / 3 | 48 (27) |
//! | vertical 2e5 / 2e3, 3 substeps | 32 (26) |
//! | vertical 2e5 / 200, horizontal 5e3 / 100 (kd · rate ≪ max force) | 50 (38) |
//! | vertical 1e5 / 1e3 | 32 (17) |
//! | vertical 1e5 / 2e3 | 32 (22) |
//! | vertical 1e5 / 1e3, horizontal 1e4 / 1e3 | 20 (16) |
//! | vertical 5e4 / 500 | 39 (8) |
//! | vertical 5e4 / 500, horizontal 1e4 / 1e3 | 34 (10) |
//! | **aimed per `aim_lead`** (1/4 into the step): vertical 5e4 / 500 | 7 (7) |
//! | aimed at the step's start, vertical 5e4 / 500 | 12 |
//! | aimed per `aim_lead`: vertical 5e4 / 500, horizontal 1e4 / 1e3 | 7 |
//! | aimed: vertical 3e4 / 300, 3e4 / 420 | 6, 7 |
//! | aimed: vertical 5e4 / 600, **5e4 / 700**, 5e4 / 850, 5e4 / 1000 | 7, **5**, 5, 8 |
//! | aimed: vertical 7e4 / 1000 | 13 |
//! | aimed: vertical 1e5 / 1e3, horizontal 1e4 / 1e3 | 23 |
//! | aimed: vertical 5e4 / 700, horizontal 1e4 / 1e3 | 5 |
//!
//! So: a softer vertical motor fixes the kinematics (29 → 8 kinematic failures from 1e6 to
//! 5e4 N/m), but energy stayed first-order low (−5 to −10 % at 1/480, 37 energy failures);
//! aiming the set-point so rapier's implicit spring is on time within the step
//! ([`world::aim_lead`]) removes that bias. With the earlier aim every energy measure tried
//! (below) drifted alike (at kp 5e4: 10 747, 11 223, 11 469, 11 602 J at 1/480, 1/960, 1/1920,
//! 1/3840 for the tripod's best walk, a clean first order), so it was the dynamics, not the
//! measure: the end-of-step aim made the spring pull `kp · v · 0.75 dt` ahead on average.
//! The softer motor matters too because that timing error scales with kp and because a
//! 1e6-N/m leg loads and unloads a foot within a step or two. Faster/slower rates and force
//! caps did not help; the docs' reduced-set result for rates 2 / 3 m/s did not carry over
//! to the full table. Why 5e4 / 700: lowest failing count of the kd scan at 5e4; 13 mm of
//! sag on a tripod's three legs (of 60 mm travel), body bounce damping ratio about 0.2.
//!
//! Energy measures tried on the aimed model (item 2 of issue 11's plan), none adopted:
//! set-point work with the step-average joint velocity in the motor law's damping term: same
//! 7 failing at 5e4 / 500 (worst energy 0.86 against 0.95), 4 against 5 at 5e4 / 700 (the
//! four-two corner passes, the 1-rad/s tripod corner worsens 1.23 → 1.63); motor-law or
//! written-back-impulse force times the joint's MEASURED displacement (positive extension
//! only): 30 % off on the slow corners, where a loaded stance leg's micro-vibration integrates
//! as positive work. The set-point work (`world`) is kept.
//!
//! rapier's contact and solver settings on the current model (full table, 1/480 × 2 against
//! 1/1920 × 2, `--average 2`, cases failing of 64; measured 2026-12-23 through a throwaway
//! environment override of `IntegrationParameters`, not kept): defaults (contact 30 Hz,
//! damping ratio 10; static 60 Hz, 10) 5; damping ratio 1 / 1 5 (four-two worst 1.36 instead
//! of 1.83); 0.5 / 0.5 5; 2 / 2 5; ratio 1 on contacts only 5; 60 / 120 Hz 5; 60 / 120 Hz
//! with ratio 1 4; ratio 1 with `friction_in_bias_pass` 4 (free corner speed 1.36);
//! 15 / 30 Hz 8; `normalized_allowed_linear_error` 1e-3 and
//! `normalized_max_corrective_velocity` 10 5 (identical to the defaults); 2 internal
//! stabilisation iterations 15. No setting passes four-two's 60-rad/s corners, so none was
//! adopted. Single-substep steps in the 10-ms budget fail more: 1/720 × 1 (9.4 ms a trial) 9,
//! 1/600 × 1 12; 1/960 × 1 (11.9 ms, over the budget) was not tabled.
//!
//! The rate limiter on finer samples (measured 2026-12-24 through a throwaway change, not
//! kept): each step's set-point ramp built from the CPG's commands at four evenly spaced
//! times within the step, so a ramp starts and ends to a quarter step, at 1/480 × 2 and at
//! the reference alike. 6 of 64 fail (four-two's 60-rad/s corner speed 1.71, its best-wave
//! point 1.37, its found point 1.05; the free 60-rad/s corner 1.30), against 5: the ramps'
//! step-quantised ends are not the four-two bias. A finer step does not cure it within reach
//! either: at 1/960 × 2 (against 1/3840 × 2, the same day) 2 of 64 fail, the tripod's 1-rad/s
//! corner dx (1.24) and four-two's 60-rad/s corner dx (1.11). That corner's speed reads
//! 0.296, 0.277, 0.260 and 0.254 cm/s at 1/480, 1/960, 1/1920 and 1/3840: down to 1/1920 its
//! error shrinks by less than half per halving of the step.
//!
//! Also measured on single cases (old model; speed at 1/480 against 1/1920, no change in
//! the errors): rapier's allowed linear error 5e-4 (was 5e-3), static contact softness
//! 240 Hz, joint warm-starting, 4 PGS iterations.
//!
//! ## History: the earlier (kp 1e6, end-of-step aim) model
//!
//! Impulse joints, dt 1/480 × 2, `--average 2`, full table against 1/1920 × 2, worst err/tol
//! per gait: tripod 5.56 (60-rad/s corner speed), ripple 3.47 (corner heading), wave 4.26
//! (corner speed), four-two 3.75 (best wave point, speed), free 9.99 (corner speed); 37 of 64
//! cases fail (re-measured for this study; these docs said 40 before). At 1/240 × 2 (against 1/960) 59 of 64
//! failed.
//!
//! Tried on the impulse-joint model, not kept (reduced set, 1/480 × 2, means of 5):
//! - acceleration-limited set-points (a trapezoidal tracker at 200, 500 or 2000 m/s², so a
//!   stroke never asks the motor for an instant velocity jump): worse, 6 or 7 of 7 failing;
//! - energy as the motor-law force times the joint's measured displacement: no better on the
//!   full table (34 of 58 failing, against 35);
//! - energy from rapier's written-back motor impulses: not a force (the write-back is one
//!   substep's PGS increment), off by 30–60 %.
//!
//! The tables that follow were measured on the earlier multibody model; its impulse-joint
//! successor behaves alike at equal dt (the reduced set at 1/480 × 2: 5 of 7 failing, worst
//! 3.33, against the multibody's 4 of 7, worst 5.34), so they still say what was ruled out.
//!
//! `cargo run --release --example convergence` prints the full table of
//! [`convergence::full_cases`] (every gait at the box corners, centre and best points) at the
//! model's step against a quarter of it; `--average N` compares means over 2N+1 neighbouring
//! points (freq shifted by multiples of 0.01 rad/s) instead of single points. Findings so far
//! (1-s trials; "err" is error / tolerance, ≤ 1 passes):
//!
//! - At dt 1/240 × 2, 54 of 58 cases fail; at 1/480 × 2, 34 of 58. The worst cases are the
//!   60 rad/s corners with phase ±π (walking backwards); freq-1 corners fail on energy.
//! - The CPG's RK4 grid is not the cause: with a 1-ms CPG step instead of 5 ms every metric
//!   was bit-identical at 1/240 (the CPG's output is a smooth function of time, evaluated
//!   exactly at each step whatever dt is). Sampling the set-points at the step's end instead
//!   of its start moved the errors but did not shrink them.
//!
//! ## Pointwise and averaged metrics: how much is chaos
//!
//! dy and heading of the symmetric gaits are chaotic in the parameters. Over nine points
//! freq ± 0.04 rad/s (0.08 %), the standard deviation at the 1/1920 reference is 0.3–1.8° in
//! heading, 0.07–0.17 mm in dy and 0.03–0.35 mm in dx (at 1/480: 0.2–3.5°, 0.02–0.33 mm,
//! 0.1–0.4 mm), against tolerances of 2° and 0.2 mm. A pointwise criterion on dy and heading
//! is therefore a coin toss for the symmetric gaits at any step. The neighbourhood MEAN is
//! stable, and against it the errors that remain are systematic (bias ≫ spread), e.g. at
//! 1/480 vs 1/1920: four-two dx 5.84 vs 4.61 mm (sd 0.30 / 0.18), turning heading −16.9° vs
//! −19.9° (sd 0.6 / 0.5), turning energy −7 %, wave corner dx −0.69 vs +0.25 mm. So there
//! are two problems: chaos (judge averages, not points) and a first-order bias (below).
//!
//! ## What was tried (reduced set, worst err per gait)
//!
//! Pointwise, dt 1/480 × 2 against 1/1920 × 2, one change at a time from the default model:
//!
//! | change | tripod | ripple | wave | four-two | free | cases failing of 7 |
//! |---|---|---|---|---|---|---|
//! | none (default) | 2.32 | 0.80 | 3.89 | 5.27 | 0.47 | 4 |
//! | `contact_recycling` off | 2.32 | 0.80 | 3.89 | 5.29 | 0.49 | 4 |
//! | `FrictionModel::Coulomb` | 2.32 | 0.80 | 3.89 | 5.27 | 0.47 | 4 (one contact point: same) |
//! | `friction_in_bias_pass` | 1.79 | 0.92 | 3.35 | 4.07 | 0.57 | 4 |
//! | 0 stabilisation iterations | 2.36 | 1.49 | 6.46 | 6.27 | 1.71 | 6 |
//! | contact softness 120 Hz / static 240 Hz | 2.13 | 1.16 | 4.35 | 7.23 | 0.85 | 6 |
//! | 2 PGS iterations + friction in bias pass | 2.05 | 1.22 | 2.92 | 4.68 | 1.16 | 6 |
//! | 4 substeps | 1.57 | 0.64 | 2.07 | 5.61 | 1.19 | 5 |
//! | motor `target_pos` at the step's start (see below) | 11.59 | 7.14 | 7.45 | 5.56 | 8.62 | 7 (energy) |
//! | motor damping passed as kd − kp·dt/2 (midpoint rule) | 2.46 | 0.96 | 5.76 | 5.69 | 0.67 | 4 |
//! | motor damping passed as kd − kp·dt | 2.59 | 1.81 | 6.72 | 4.81 | 0.57 | 6 |
//! | both of the last two | 11.77 | 7.66 | 8.17 | 3.45 | 9.16 | 7 (energy) |
//! | `vertical_kp` 3e5 | 2.59 | 3.20 | 7.74 | 1.97 | 0.89 | 6 |
//! | `vertical_kd` 3e4 | 2.37 | 3.90 | 8.00 | 6.58 | 0.59 | 5 |
//! | `vertical_kd` 600 | 3.52 | 9.18 | 10.10 | 3.92 | 9.80 | 7 |
//! | `vertical_kp` 2e5, `vertical_kd` 2000 | 2.87 | 0.61 | 2.83 | 3.64 | 2.22 | 4 |
//! | `vertical_max_force` 4000 | 3.12 | 2.45 | 6.18 | 2.20 | 3.53 | 7 |
//! | `horizontal_kp` 1e4, `horizontal_kd` 1e3 | 1.40 | 0.49 | 3.05 | 1.42 | 0.82 | 4 |
//! | `horizontal_max_force` 5000 | 2.86 | 6.07 | 2.75 | 1.85 | 1.48 | 7 |
//! | friction 2 | 4.27 | 6.36 | 3.73 | 2.78 | 4.44 | 6 |
//! | friction 0.4 | 2.17 | 0.85 | 1.81 | 3.08 | 1.68 | 4 |
//! | `extend_rate` 10 | 1.35 | 0.86 | 7.42 | 2.63 | 0.67 | 4 |
//! | rates: extend 2, retract 3 m/s | 2.07 | 1.42 | 5.37 | 1.25 | 1.97 | 7 |
//! | dt 1/960 × 2 (vs 1/3840) | 2.08 | 0.60 | 0.95 | 2.40 | 0.29 | 2 |
//! | dt 1/960 × 1 (vs 1/3840) | 2.28 | 0.44 | 1.97 | 1.09 | 0.44 | 3 |
//!
//! Pointwise numbers of this size move by ±1 under any change (chaos above), so the same
//! candidates were re-measured on neighbourhood means (9 points, freq ± 0.04 rad/s):
//!
//! | change (mean of 9 points) | tripod | ripple | wave | four-two | free |
//! |---|---|---|---|---|---|
//! | none, 1/240 vs 1/960 | 4.00 dy | 7.56 dy | 13.40 dx | 7.05 dx | 1.37 dy |
//! | none, 1/480 vs 1/1920 | 1.61 dy | 1.03 dy | 4.70 dx | 5.34 dx | 0.63 |
//! | none, 1/960 vs 1/3840 | 2.01 E | 0.62 | 0.99 | 3.62 speed | 0.53 |
//! | 4 substeps | 1.40 | 0.39 | 2.17 | 5.84 | 0.76 |
//! | friction in bias pass | 1.58 | 0.73 | 4.05 | 5.44 | 0.42 |
//! | damping kd − kp·dt/2 | 1.72 | 1.34 | 6.98 | 5.79 | 0.48 |
//! | motor `target_pos` at step start | 11.47 | 7.15 | 7.87 | 5.75 | 8.56 |
//! | friction 0.4 | 1.96 | 0.80 | 2.37 | 3.32 | 1.82 |
//! | horizontal 1e4 / 1e3 | 1.29 | 0.51 | 3.52 | 2.97 | 0.61 |
//! | rates 2 / 3 m/s, 1/240 vs 1/960 | 2.89 E | 2.39 E | 2.78 E | 2.72 E | 3.04 E |
//! | rates 2 / 3 m/s, 1/480 vs 1/1920 | 1.92 E | 1.40 E | 1.74 E | 1.38 E | 1.86 E |
//! | rates 2 / 3 m/s + horizontal 1e4 / 1e3 | 1.73 E | 1.37 E | 1.53 E | 1.03 E | 1.78 E |
//! | rates 2 / 3 m/s, 1/960 vs 1/3840 | 1.55 E (turn) | 0.70 E | 2.06 dy (corner) | 0.67 E | 0.89 E |
//! | rates 2 / 3 m/s + target at step start | 12.30 E | 5.44 E | 5.74 E | 0.45 | 6.55 E |
//!
//! (E: energy is the worst metric.) So: with the slow rates every kinematic metric of the
//! reduced set converges on average at 1/480, and what is left is energy, low by 5–9 % at
//! 1/480 and 3–8 % at 1/960, i.e. first order. Solver and contact settings do not matter.
//!
//! ## The motor law (the suspect of the earlier model; resolved by `aim_lead`, above)
//!
//! rapier's force-based multibody motor (`unit_joint_motor_constraint`,
//! `MotorModel::combine_coefficients`) is implicit Euler: the impulse it applies over a step is
//! `dt · [kp (x_t − x_n) + (kd + kp dt)(v_t − v_{n+1})]
//!  = dt · [kp (x_t + dt v_t − x_{n+1}) + kd (v_t − v_{n+1})]`, clamped to `max_force · dt`.
//! [`world::World::step`] passes the END-of-step target as `x_t` together with its rate
//! `v_t`, so the spring aims one step AHEAD (`x_t + dt v_t`; `kp · v_t · dt` is 6250 N at
//! the 3 m/s extension rate and 1/480, against `vertical_max_force` 2000 N). Passing the
//! start-of-step target instead (the consistent implicit Euler) raises energy by 12 % at
//! 1/1920 and 60 % at 1/480 (tables), so energy, and the gaits, hinge on that one-step term.
//! The motors also spend much of each stroke at their force cap: counting the motor-steps with
//! a positive set-point increment (those that add to the energy) whose motor-law force exceeds
//! `max_force`, 1-s trials at 1/480 vs 1/1920: tripod best walk 28 % / 22 %, ripple 41 % /
//! 37 %, wave 41 % / 35 %, four-two 22 % / 21 %, free 43 % / 36 %, turning tripod 26 % / 20 %
//! (including the lead term changes these by < 2 %). A force-capped motor is a bang-bang
//! source whose switching instants resolve only to one step, and the set-point work
//! (`F⁺ × Δtarget`, F from the same law) inherits it; that fits an error that falls about
//! linearly and is chaotic from point to point, but it is not proven to be the cause.
//!
//! What was then listed to try, and what came of it (full table, above): motor laws rarely at
//! their cap (softer kp, kd · rate ≪ max force, slower strokes) — softer kp helped the
//! kinematics, the cap and rate changes did not; a consistent aim — the start-of-step aim of
//! the table above is consistent only at one substep, [`world::aim_lead`] at any; other
//! energy measures — none better than the set-point work once the aim is right.
//!
//! Multibody model, full table with `--average 2` (means of 5 points), worst err per gait, 58
//! cases:
//! dt 1/480 × 2 vs 1/1920: tripod 8.80 (corner dx), ripple 3.61 (corner heading), wave 3.86
//! (corner dx), four-two 4.98 (best walk dx), free 7.81 (corner dx); 32 of 58 fail (pointwise:
//! 34). dt 1/960 × 2 vs 1/3840: tripod 7.18 (corner dx), ripple 2.37 (corner speed), wave
//! 1.94 (corner speed), four-two 3.27 (best walk dx), free 6.16 (corner dx); 23 of 58 fail.
//! The worst are still the 60 rad/s corners walking backwards (phase ±π).
//!
//! A trial starts from a settled robot (legs ramped to full extension over 0.3 s, held 0.3 s:
//! extending at the rate limit from rest would launch the body) and the CPG warmed up on its
//! limit cycle; set-points are the CPG's commands sampled at each step's start.
//! Determinism: single-threaded rapier, no randomness; the same inputs give bit-identical
//! metrics (tests/sim_robot.rs pins a snapshot).

pub mod convergence;
pub mod evaluator;
pub mod metrics;
pub mod profile;
pub mod robot;
pub mod terrain;
pub mod transition;
pub mod trial;
pub mod world;

pub use evaluator::HexapodEvaluator;
pub use metrics::{Metrics, PoseSample};
pub use robot::RobotModel;
pub use terrain::TerrainSetup;
pub use transition::{Transition, RECENTRE_SECONDS};
pub use trial::{
    cpg_config, settled_pose, simulate, simulate_controller, simulate_controller_sequence,
    simulate_sequence, CpgController, Hexapod, SequenceResult, TrialResult, TrialSetup,
};
pub use world::{Controller, LegSetpoint, Stepping, World};

/// Why a simulation could not be built or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("unknown robot override '{0}' (known: {known})", known = robot::OVERRIDE_NAMES.join(", "))]
    UnknownOverride(String),
    #[error("robot override '{name}' = {value} is not a finite non-negative number")]
    BadOverride { name: String, value: f64 },
    #[error("time step {0} s is not in (0, 0.02]")]
    BadStepping(f64),
    #[error("incline {0} rad is not in (-90°, 90°)")]
    BadSlope(f64),
    #[error("unknown robot model '{0}' (built in: hexapod)")]
    UnknownModel(String),
    #[error("the hexapod has no parameter '{0}' (known: freq, phase, amp_l, amp_r, amp, free-gait leg phases)")]
    UnknownParam(String),
    #[error("the hexapod has no context '{0}' (known: slope, target, target_x, target_y)")]
    UnknownContext(String),
    #[error("trial length {0} s is not a positive number")]
    BadTrialLength(f64),
    #[error("building the robot failed: {0}")]
    Build(&'static str),
    #[error("the simulation diverged: {0}")]
    Diverged(String),
}
