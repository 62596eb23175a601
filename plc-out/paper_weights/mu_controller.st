(*
    FB_MuController: discrete robust controller for IEC 61131-3.
    GENERATED FILE - DO NOT EDIT. Regenerate it with muplc instead.

    Generator   : muplc 0.1.0
    Config hash : 85b817c74866f3a99b78d6ca1bf90bb659b258788d0c14a8a7de1911733a88b6
    Source      : paper_weights: mu-controller of order 14 reduced to 4, anti-windup M = B2 + H12

    Sample time : Ts = 0.01 s. Call this block exactly once per Ts, from a
                  cyclic task with that period; the coefficients are only valid
                  for it.
    Equations   : e[k] = r[k] - y[k]
                  x[k+1] = A x[k] + B_e e[k] + B_s u_sat[k]
                  u[k] = C x[k] + D e[k],  u_limited[k] = LIMIT(u_min, u[k], u_max)
                  with u_min = -1.0, u_max = 1.0.
    Actuator    : drive the valve with u_valve, not u_limited. The controller was
                  identified and designed through a dead-band compensation
                  u_valve = comp(u_limited) with dead band d = 0.1741943359375 and ramp
                  half-width w = 0.02:
                    comp(v) = d + (1 - d) v      for v > w,
                              -d + (1 - d) v     for v < -w,
                              v (d + (1 - d) w)/w otherwise;
                  comp maps [-1, 1] onto [-1, 1]. Signal domains: r, y and e
                  are the measurement's; u, u_limited, u_min, u_max and the
                  states are the controller's (compensated, linear) domain;
                  u_valve and u_sat are valve commands (duty).
    u_sat       : at call k, input u_sat must carry u_sat[k-1], the valve command
                  that was actually applied since the previous call (u_valve
                  after any limiting downstream). The block maps it back,
                  u_sat_lin = comp^-1(u_sat), and uses u_sat_lin wherever the
                  equations say u_sat: it first completes the pending update
                  x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat_lin[k-1], skipped on
                  the first call after power-up, reset or disable, then
                  computes u[k].
    Order       : 4 states
    Realization : dense state matrix A (full realization)
    Element type: REAL (IEEE 754 32-bit binary floating point)
    Rounding    : muplc verified this block bit for bit with every operation
                  rounded to 32 bits (no fused multiply-add, no wider
                  intermediates); a target that contracts a*b + c or keeps wider
                  intermediates may differ from that reference in the last bits.
    Code form   : FOR loops over state and coefficient arrays (VAR CONSTANT)
    Cost / call : 31 multiplications (multiply-accumulates), 27 additions,
                  4 state copies, 6 comparisons; 38 stored coefficients.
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
    r : REAL; (* reference r[k] *)
    y : REAL; (* measurement y[k] *)
    u_sat : REAL; (* valve command applied since the previous call, u_sat[k-1] *)
    reset : BOOL; (* TRUE: set the reset state *)
    enable : BOOL; (* FALSE: output zero, hold the reset state *)
END_VAR
VAR_OUTPUT
    u : REAL; (* control u[k] = C x[k] + D e[k] *)
    u_limited : REAL; (* LIMIT(u_min, u, u_max) *)
    u_valve : REAL; (* actuator command comp(u_limited), dead band compensated *)
END_VAR
VAR
    x : ARRAY[1..4] OF REAL := [4(0.0)]; (* states x[k] *)
    x_next : ARRAY[1..4] OF REAL := [4(0.0)]; (* next states: x is not overwritten while it is read *)
    e : REAL := 0.0; (* control error e[k] = r - y *)
    e_prev : REAL := 0.0; (* e[k-1] *)
    u_sat_lin : REAL := 0.0; (* comp^-1(u_sat): the applied control in the controller's domain *)
    acc : REAL := 0.0; (* running sum of products *)
    pending : BOOL := FALSE; (* TRUE: the next call completes a state update *)
    i : INT;
    j : INT;
END_VAR
VAR CONSTANT
    (* state matrix, one row per line *)
    A : ARRAY[1..4, 1..4] OF REAL := [
        0.768739343, -0.150154367, 0.0780212283, 9.5818378E-3,
        9.48989578E-3, -0.963145733, -0.0379053541, -4.58947057E-3,
        -0.0807898343, -0.0270051211, 0.953844905, -0.014423538,
        9.91829485E-3, 3.00912838E-3, 0.0144185051, 0.989461243];
    (* input vector of the control error *)
    B_E : ARRAY[1..4] OF REAL := [
        0.0100169387, 0.108297758, 1.86952006E-3, -2.30588586E-4];
    (* input vector of the applied control u_sat *)
    B_S : ARRAY[1..4] OF REAL := [
        0.510739028, -0.1671222, 0.062919572, -9.88752674E-3];
    (* output row *)
    C : ARRAY[1..4] OF REAL := [
        0.52276504, 0.157118291, -0.0621858165, -9.77656618E-3];
    D : REAL := 0.588241637; (* feedthrough of the control error *)
    U_MIN : REAL := -1.0; (* lower control limit *)
    U_MAX : REAL := 1.0; (* upper control limit *)
    COMP_D : REAL := 0.174194336; (* dead band d added outside the ramp *)
    COMP_GAIN : REAL := 0.825805664; (* 1 - d *)
    COMP_RAMP : REAL := 0.0199999996; (* half-width w of the ramp through zero *)
    COMP_SLOPE : REAL := 9.53552246; (* ramp slope (d + (1 - d) w) / w *)
    COMP_INV_GAIN : REAL := 1.21093869; (* 1 / (1 - d) *)
    COMP_INV_SLOPE : REAL := 0.104871027; (* w / (d + (1 - d) w) *)
    COMP_EDGE : REAL := 0.190710455; (* d + (1 - d) w: the valve command at the end of the ramp *)
END_VAR

e := r - y;
(* the applied valve command in the controller's domain: comp^-1(u_sat) *)
IF u_sat > COMP_EDGE THEN
    u_sat_lin := (u_sat - COMP_D) * COMP_INV_GAIN;
ELSIF u_sat < -COMP_EDGE THEN
    u_sat_lin := (u_sat + COMP_D) * COMP_INV_GAIN;
ELSE
    u_sat_lin := u_sat * COMP_INV_SLOPE;
END_IF;
IF enable THEN
    IF reset THEN
        (* reset state, no pending update *)
        FOR i := 1 TO 4 DO
            x[i] := REAL#0.0;
        END_FOR;
    ELSIF pending THEN
        (* x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1], through x_next *)
        FOR i := 1 TO 4 DO
            acc := A[i, 1] * x[1];
            FOR j := 2 TO 4 DO
                acc := acc + A[i, j] * x[j];
            END_FOR;
            x_next[i] := acc + B_E[i] * e_prev + B_S[i] * u_sat_lin;
        END_FOR;
        FOR i := 1 TO 4 DO
            x[i] := x_next[i];
        END_FOR;
    END_IF;
    acc := C[1] * x[1];
    FOR i := 2 TO 4 DO
        acc := acc + C[i] * x[i];
    END_FOR;
    u := acc + D * e;
    e_prev := e;
    pending := TRUE;
ELSE
    (* disabled: reset state, no pending update, zero output *)
    FOR i := 1 TO 4 DO
        x[i] := REAL#0.0;
    END_FOR;
    pending := FALSE;
    u := REAL#0.0;
END_IF;
u_limited := LIMIT(U_MIN, u, U_MAX);
(* dead-band compensation: the valve command comp(u_limited) *)
IF u_limited > COMP_RAMP THEN
    u_valve := COMP_D + COMP_GAIN * u_limited;
ELSIF u_limited < -COMP_RAMP THEN
    u_valve := -COMP_D + COMP_GAIN * u_limited;
ELSE
    u_valve := u_limited * COMP_SLOPE;
END_IF;
END_FUNCTION_BLOCK
