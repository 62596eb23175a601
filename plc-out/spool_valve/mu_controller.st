(*
    FB_MuController: discrete robust controller for IEC 61131-3.
    GENERATED FILE - DO NOT EDIT. Regenerate it with muplc instead.

    Generator   : muplc 0.1.0
    Config hash : d4eedd36e5d5f667d900f8749e510c7bf935637e317bf3bd8a3be44372fdc2de
    Source      : spool_valve: mu-controller of order 20 reduced to 6, anti-windup M = B2 + H12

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
    Order       : 6 states
    Realization : dense state matrix A (full realization)
    Element type: REAL (IEEE 754 32-bit binary floating point)
    Rounding    : muplc verified this block bit for bit with every operation
                  rounded to 32 bits (no fused multiply-add, no wider
                  intermediates); a target that contracts a*b + c or keeps wider
                  intermediates may differ from that reference in the last bits.
    Code form   : FOR loops over state and coefficient arrays (VAR CONSTANT)
    Cost / call : 57 multiplications (multiply-accumulates), 51 additions,
                  6 state copies, 6 comparisons; 64 stored coefficients.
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
    x : ARRAY[1..6] OF REAL := [6(0.0)]; (* states x[k] *)
    x_next : ARRAY[1..6] OF REAL := [6(0.0)]; (* next states: x is not overwritten while it is read *)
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
    A : ARRAY[1..6, 1..6] OF REAL := [
        0.859731257, -0.0931453034, 0.260221064, 6.42756326E-3, -0.0841781422, -0.014724087,
        -0.0181572773, -0.985981584, -0.092485711, -2.14492669E-3, 0.028256109, 4.91123926E-3,
        -0.265096724, -0.0592261739, 0.0254189074, 0.047164198, -0.531008124, -0.100193329,
        -6.54317159E-3, -1.81676704E-3, 0.0471318439, 0.988908291, 0.134619787, -9.07874055E-5,
        -0.08572115, -0.0233122334, 0.530756474, -0.134611204, 0.638194263, -0.0682703927,
        -0.0149934813, -4.1881525E-3, 0.100143299, 9.22710897E-5, -0.0682681724, 0.986728966];
    (* input vector of the control error *)
    B_E : ARRAY[1..6] OF REAL := [
        2.69807503E-3, 0.0623313822, 3.25733563E-3, 8.32358128E-5, -1.94447188E-4, -4.06285435E-5];
    (* input vector of the applied control u_sat *)
    B_S : ARRAY[1..6] OF REAL := [
        0.358470351, -0.0895550698, 0.331071138, 3.74531373E-3, 0.0576096103, 8.60373583E-3];
    (* output row *)
    C : ARRAY[1..6] OF REAL := [
        0.363497972, 0.090447247, -0.329532802, -3.73062748E-3, 0.0573689267, 8.5680997E-3];
    D : REAL := 0.737937808; (* feedthrough of the control error *)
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
        FOR i := 1 TO 6 DO
            x[i] := REAL#0.0;
        END_FOR;
    ELSIF pending THEN
        (* x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1], through x_next *)
        FOR i := 1 TO 6 DO
            acc := A[i, 1] * x[1];
            FOR j := 2 TO 6 DO
                acc := acc + A[i, j] * x[j];
            END_FOR;
            x_next[i] := acc + B_E[i] * e_prev + B_S[i] * u_sat_lin;
        END_FOR;
        FOR i := 1 TO 6 DO
            x[i] := x_next[i];
        END_FOR;
    END_IF;
    acc := C[1] * x[1];
    FOR i := 2 TO 6 DO
        acc := acc + C[i] * x[i];
    END_FOR;
    u := acc + D * e;
    e_prev := e;
    pending := TRUE;
ELSE
    (* disabled: reset state, no pending update, zero output *)
    FOR i := 1 TO 6 DO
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
