(*
    FB_MuController: discrete robust controller for IEC 61131-3.
    GENERATED FILE - DO NOT EDIT. Regenerate it with muplc instead.

    Generator   : muplc 0.1.0
    Config hash : d32b15454f0ae4b0e2d5c30c6e903bb65eec92a6ea0a707e042e78e0c3c58cb6
    Source      : dryer: mu-controller of order 18 reduced to 5, anti-windup M = 0

    Sample time : Ts = 0.080000000000000002 s. Call this block exactly once per Ts, from a
                  cyclic task with that period; the coefficients are only valid
                  for it.
    Equations   : e[k] = r[k] - y[k]
                  x[k+1] = A x[k] + B_e e[k] + B_s u_sat[k]
                  u[k] = C x[k] + D e[k],  u_limited[k] = LIMIT(u_min, u[k], u_max)
                  with u_min = -1.5, u_max = 1.5.
    Units       : r, y and e in V; u, u_limited, u_min, u_max,
                  u_sat and u_valve in V (the config's y_unit, u_unit).
    Operating pt: u0 = 4.9940000000000015 V, y0 = 4.8433722800000005 V
                  (removed from the data before identification: the controller
                  works in deviations from them). Interface in absolute
                  (engineering) units: r, y, u_sat and
                  u_valve; e = (r - y0) - (y - y0) = r - y, so y0 cancels and
                  enters no arithmetic. u, u_limited and the states are
                  deviations; u_valve is built from u_limited + u0 and u_sat
                  enters as a deviation. Limits: u_min, u_max as deviations,
                  3.4940000000000015 V and 6.4940000000000015 V absolute.
    Actuator    : drive the actuator with u_valve; without dead-band
                  compensation u_valve = u_limited + u0.
    u_sat       : at call k, input u_sat must carry u_sat[k-1], the control that
                  was actually applied to the actuator since the previous call
                  (after any limiting downstream). The block first completes the
                  pending update x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1],
                  skipped on the first call after power-up, reset or disable,
                  then computes u[k].
    Order       : 5 states
    Realization : dense state matrix A (full realization)
    Element type: REAL (IEEE 754 32-bit binary floating point)
    Rounding    : muplc verified this block bit for bit with every operation
                  rounded to 32 bits (no fused multiply-add, no wider
                  intermediates); a target that contracts a*b + c or keeps wider
                  intermediates may differ from that reference in the last bits.
    Code form   : FOR loops over state and coefficient arrays (VAR CONSTANT)
    Cost / call : 41 multiplications (multiply-accumulates), 38 additions,
                  5 state copies, 2 comparisons; 44 stored coefficients.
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
    r : REAL; (* reference r[k]; in V *)
    y : REAL; (* measurement y[k]; in V *)
    u_sat : REAL; (* control applied since the previous call, u_sat[k-1]; in V *)
    reset : BOOL; (* TRUE: set the reset state *)
    enable : BOOL; (* FALSE: output zero, hold the reset state *)
END_VAR
VAR_OUTPUT
    u : REAL; (* control u[k] = C x[k] + D e[k]; in V *)
    u_limited : REAL; (* LIMIT(u_min, u, u_max); in V *)
    u_valve : REAL; (* actuator command, = u_limited (no dead-band compensation); in V *)
END_VAR
VAR
    x : ARRAY[1..5] OF REAL := [5(0.0)]; (* states x[k] *)
    x_next : ARRAY[1..5] OF REAL := [5(0.0)]; (* next states: x is not overwritten while it is read *)
    e : REAL := 0.0; (* control error e[k] = r - y; in V *)
    e_prev : REAL := 0.0; (* e[k-1]; in V *)
    u_sat_lin : REAL := 0.0; (* u_sat - u0: the applied control as a deviation; in V *)
    u_abs : REAL := 0.0; (* u_limited + u0: the limited control in absolute units; in V *)
    acc : REAL := 0.0; (* running sum of products *)
    pending : BOOL := FALSE; (* TRUE: the next call completes a state update *)
    i : INT;
    j : INT;
END_VAR
VAR CONSTANT
    (* state matrix, one row per line *)
    A : ARRAY[1..5, 1..5] OF REAL := [
        0.999597847, 1.47906528E-3, -3.59463447E-5, -6.60665173E-5, 2.8001464E-11,
        1.47906528E-3, 0.19232896, 0.249617293, 0.147476986, -5.53779182E-6,
        3.59463447E-5, -0.249617293, 0.73962003, -0.351952851, -5.74795195E-6,
        -6.60665173E-5, 0.147476986, 0.351952851, 0.0892380774, 1.34905873E-4,
        2.57311793E-12, 5.53778136E-6, -5.74789419E-6, -1.34906062E-4, -5.16384935E-5];
    (* input vector of the control error *)
    B_E : ARRAY[1..5] OF REAL := [
        0.395157009, -0.726899505, -0.0171336737, 0.0321478583, 1.71476322E-9];
    (* input vector of the applied control u_sat *)
    B_S : ARRAY[1..5] OF REAL := [
        0.0, 0.0, 0.0, 0.0, 0.0];
    (* output row *)
    C : ARRAY[1..5] OF REAL := [
        0.395157009, -0.726899505, 0.0171336737, 0.0321478583, -1.6722782E-9];
    D : REAL := -0.0; (* feedthrough of the control error *)
    U_MIN : REAL := -1.5; (* lower control limit; in V *)
    U_MAX : REAL := 1.5; (* upper control limit; in V *)
    U0 : REAL := 4.99399996; (* operating point u0 of the actuator command (absolute units); in V *)
END_VAR

e := r - y;
(* the applied command as a deviation from the operating point *)
u_sat_lin := u_sat - U0;
IF enable THEN
    IF reset THEN
        (* reset state, no pending update *)
        FOR i := 1 TO 5 DO
            x[i] := REAL#0.0;
        END_FOR;
    ELSIF pending THEN
        (* x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1], through x_next *)
        FOR i := 1 TO 5 DO
            acc := A[i, 1] * x[1];
            FOR j := 2 TO 5 DO
                acc := acc + A[i, j] * x[j];
            END_FOR;
            x_next[i] := acc + B_E[i] * e_prev + B_S[i] * u_sat_lin;
        END_FOR;
        FOR i := 1 TO 5 DO
            x[i] := x_next[i];
        END_FOR;
    END_IF;
    acc := C[1] * x[1];
    FOR i := 2 TO 5 DO
        acc := acc + C[i] * x[i];
    END_FOR;
    u := acc + D * e;
    e_prev := e;
    pending := TRUE;
ELSE
    (* disabled: reset state, no pending update, zero output *)
    FOR i := 1 TO 5 DO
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
