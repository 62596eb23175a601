(*
    FB_MuController: discrete robust controller for IEC 61131-3.
    GENERATED FILE - DO NOT EDIT. Regenerate it with muplc instead.

    Generator   : muplc 0.1.0
    Config hash : a6134267be4374902abac84243d521fb283c1f8825e6d48442f195913b4553f4
    Source      : measured_data: mu-controller of order 22 reduced to 7, anti-windup M = B2 + H12

    Sample time : Ts = 0.01 s. Call this block exactly once per Ts, from a
                  cyclic task with that period; the coefficients are only valid
                  for it.
    Equations   : e[k] = r[k] - y[k]
                  x[k+1] = A x[k] + B_e e[k] + B_s u_sat[k]
                  u[k] = C x[k] + D e[k],  u_limited[k] = LIMIT(u_min, u[k], u_max)
                  with u_min = -1.0, u_max = 1.0.
    Units       : r, y and e in mm; u, u_limited, u_min, u_max,
                  u_sat and u_valve in 1 (the config's y_unit, u_unit).
    Operating pt: u0 = 0.003295644609209294, y0 = 0.022856844297616963 mm
                  (removed from the data before identification: the controller
                  works in deviations from them). Interface in absolute
                  (engineering) units: r, y, u_sat and
                  u_valve; e = (r - y0) - (y - y0) = r - y, so y0 cancels and
                  enters no arithmetic. u, u_limited and the states are
                  deviations; u_valve is built from u_limited + u0 and u_sat
                  enters as a deviation. Limits: u_min, u_max as deviations,
                  -0.9967043553907907 and 1.0032956446092094 absolute.
    Actuator    : drive the actuator with u_valve; without dead-band
                  compensation u_valve = u_limited + u0.
    u_sat       : at call k, input u_sat must carry u_sat[k-1], the control that
                  was actually applied to the actuator since the previous call
                  (after any limiting downstream). The block first completes the
                  pending update x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1],
                  skipped on the first call after power-up, reset or disable,
                  then computes u[k].
    Order       : 7 states
    Realization : dense state matrix A (full realization)
    Element type: REAL (IEEE 754 32-bit binary floating point)
    Rounding    : muplc verified this block bit for bit with every operation
                  rounded to 32 bits (no fused multiply-add, no wider
                  intermediates); a target that contracts a*b + c or keeps wider
                  intermediates may differ from that reference in the last bits.
    Code form   : FOR loops over state and coefficient arrays (VAR CONSTANT)
    Cost / call : 71 multiplications (multiply-accumulates), 66 additions,
                  7 state copies, 2 comparisons; 74 stored coefficients.
    Reset       : reset = TRUE (with enable = TRUE) sets the states to
                  zero, skips the update, and outputs u = D e.
    Enable      : enable = FALSE outputs u = 0.0, u_limited = LIMIT(u_min, 0.0,
                  u_max) and u_valve from it, holds the states at their reset
                  value (zero) and clears the pending update: the first call
                  with enable = TRUE acts like the first call after a reset.
    Power-up    : states zero, no update pending.
*)
FUNCTION_BLOCK FB_MuController
VAR_INPUT
    r : REAL; (* reference r[k]; in mm *)
    y : REAL; (* measurement y[k]; in mm *)
    u_sat : REAL; (* control applied since the previous call, u_sat[k-1]; in 1 *)
    reset : BOOL; (* TRUE: set the reset state *)
    enable : BOOL; (* FALSE: output zero, hold the reset state *)
END_VAR
VAR_OUTPUT
    u : REAL; (* control u[k] = C x[k] + D e[k]; in 1 *)
    u_limited : REAL; (* LIMIT(u_min, u, u_max); in 1 *)
    u_valve : REAL; (* actuator command, = u_limited (no dead-band compensation); in 1 *)
END_VAR
VAR
    x : ARRAY[1..7] OF REAL := [7(0.0)]; (* states x[k] *)
    x_next : ARRAY[1..7] OF REAL := [7(0.0)]; (* next states: x is not overwritten while it is read *)
    e : REAL := 0.0; (* control error e[k] = r - y; in mm *)
    e_prev : REAL := 0.0; (* e[k-1]; in mm *)
    u_sat_lin : REAL := 0.0; (* u_sat - u0: the applied control as a deviation; in 1 *)
    u_abs : REAL := 0.0; (* u_limited + u0: the limited control in absolute units; in 1 *)
    acc : REAL := 0.0; (* running sum of products *)
    pending : BOOL := FALSE; (* TRUE: the next call completes a state update *)
    i : INT;
    j : INT;
END_VAR
VAR CONSTANT
    (* state matrix, one row per line *)
    A : ARRAY[1..7, 1..7] OF REAL := [
        0.57406044, 0.387793303, -0.332600027, 0.157535523, -0.0786767378, -0.0149744982, 8.81154649E-3,
        -0.136296242, 0.901647866, 0.216203749, -0.105522782, 0.0444557965, 7.92815816E-3, -4.50702058E-3,
        0.373317391, -0.0737342909, 0.770242512, 0.424968153, -0.0534557998, -4.92852647E-3, 1.68490026E-3,
        0.162077978, 0.0326930843, -0.389923841, 0.55606252, 0.203987673, 0.0461144485, -0.0298316032,
        -0.0786235631, -4.73253289E-3, 0.0327478051, 0.196003333, 0.83286643, -0.0624843873, 0.0526172146,
        0.012080322, 2.01338506E-3, 2.27790419E-3, -0.0401394591, 0.0592271388, -0.899303079, -0.342750639,
        0.010486369, -1.09866017E-3, -6.16562844E-4, -0.0303204432, 0.0528946593, 0.33932066, -0.892026961];
    (* input vector of the control error *)
    B_E : ARRAY[1..7] OF REAL := [
        -0.389122397, -0.0494015142, 0.0279847756, 0.306384206, -0.109809704, 0.0244571734,
        5.49471006E-3];
    (* input vector of the applied control u_sat *)
    B_S : ARRAY[1..7] OF REAL := [
        0.72484231, -0.420290619, -0.134740338, -0.231247544, 0.0389530584, 3.07018519E-3,
        -4.49701212E-3];
    (* output row *)
    C : ARRAY[1..7] OF REAL := [
        -0.910058677, 0.15585503, -0.137997925, 0.339001924, -0.0906380564, -0.0125887925,
        6.23186398E-3];
    D : REAL := 0.31974113; (* feedthrough of the control error *)
    U_MIN : REAL := -1.0; (* lower control limit; in 1 *)
    U_MAX : REAL := 1.0; (* upper control limit; in 1 *)
    U0 : REAL := 3.29564465E-3; (* operating point u0 of the actuator command (absolute units); in 1 *)
END_VAR

e := r - y;
(* the applied command as a deviation from the operating point *)
u_sat_lin := u_sat - U0;
IF enable THEN
    IF reset THEN
        (* reset state, no pending update *)
        FOR i := 1 TO 7 DO
            x[i] := REAL#0.0;
        END_FOR;
    ELSIF pending THEN
        (* x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1], through x_next *)
        FOR i := 1 TO 7 DO
            acc := A[i, 1] * x[1];
            FOR j := 2 TO 7 DO
                acc := acc + A[i, j] * x[j];
            END_FOR;
            x_next[i] := acc + B_E[i] * e_prev + B_S[i] * u_sat_lin;
        END_FOR;
        FOR i := 1 TO 7 DO
            x[i] := x_next[i];
        END_FOR;
    END_IF;
    acc := C[1] * x[1];
    FOR i := 2 TO 7 DO
        acc := acc + C[i] * x[i];
    END_FOR;
    u := acc + D * e;
    e_prev := e;
    pending := TRUE;
ELSE
    (* disabled: reset state, no pending update, zero output *)
    FOR i := 1 TO 7 DO
        x[i] := REAL#0.0;
    END_FOR;
    pending := FALSE;
    u := REAL#0.0;
END_IF;
u_limited := LIMIT(U_MIN, u, U_MAX);
(* back to absolute units: the operating point u0 added *)
u_abs := u_limited + U0;
u_valve := u_abs;
END_FUNCTION_BLOCK
