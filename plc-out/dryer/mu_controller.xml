<?xml version="1.0" encoding="utf-8"?>
<project xmlns="http://www.plcopen.org/xml/tc6_0201">
  <fileHeader companyName="muplc" productName="muplc" productVersion="0.1.0" creationDateTime="1970-01-01T00:00:00"/>
  <contentHeader name="FB_MuController">
    <coordinateInfo>
      <fbd>
        <scaling x="1" y="1"/>
      </fbd>
      <ld>
        <scaling x="1" y="1"/>
      </ld>
      <sfc>
        <scaling x="1" y="1"/>
      </sfc>
    </coordinateInfo>
  </contentHeader>
  <types>
    <dataTypes/>
    <pous>
      <pou name="FB_MuController" pouType="functionBlock">
        <interface>
          <inputVars>
            <variable name="r">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">reference r[k]; in V</xhtml>
              </documentation>
            </variable>
            <variable name="y">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">measurement y[k]; in V</xhtml>
              </documentation>
            </variable>
            <variable name="u_sat">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">control applied since the previous call, u_sat[k-1]; in V</xhtml>
              </documentation>
            </variable>
            <variable name="reset">
              <type>
                <BOOL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">TRUE: set the reset state</xhtml>
              </documentation>
            </variable>
            <variable name="enable">
              <type>
                <BOOL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">FALSE: output zero, hold the reset state</xhtml>
              </documentation>
            </variable>
          </inputVars>
          <outputVars>
            <variable name="u">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">control u[k] = C x[k] + D e[k]; in V</xhtml>
              </documentation>
            </variable>
            <variable name="u_limited">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">LIMIT(u_min, u, u_max); in V</xhtml>
              </documentation>
            </variable>
            <variable name="u_valve">
              <type>
                <REAL/>
              </type>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">actuator command, = u_limited (no dead-band compensation); in V</xhtml>
              </documentation>
            </variable>
          </outputVars>
          <localVars>
            <variable name="x">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value repetitionValue="5">
                    <simpleValue value="0.0"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">states x[k]</xhtml>
              </documentation>
            </variable>
            <variable name="x_next">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value repetitionValue="5">
                    <simpleValue value="0.0"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">next states: x is not overwritten while it is read</xhtml>
              </documentation>
            </variable>
            <variable name="e">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">control error e[k] = r - y; in V</xhtml>
              </documentation>
            </variable>
            <variable name="e_prev">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">e[k-1]; in V</xhtml>
              </documentation>
            </variable>
            <variable name="u_sat_lin">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">u_sat - u0: the applied control as a deviation; in V</xhtml>
              </documentation>
            </variable>
            <variable name="u_abs">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">u_limited + u0: the limited control in absolute units; in V</xhtml>
              </documentation>
            </variable>
            <variable name="acc">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">running sum of products</xhtml>
              </documentation>
            </variable>
            <variable name="pending">
              <type>
                <BOOL/>
              </type>
              <initialValue>
                <simpleValue value="FALSE"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">TRUE: the next call completes a state update</xhtml>
              </documentation>
            </variable>
            <variable name="i">
              <type>
                <INT/>
              </type>
            </variable>
            <variable name="j">
              <type>
                <INT/>
              </type>
            </variable>
          </localVars>
          <localVars constant="true">
            <variable name="A">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value>
                    <simpleValue value="0.999597847"/>
                  </value>
                  <value>
                    <simpleValue value="1.47906528E-3"/>
                  </value>
                  <value>
                    <simpleValue value="-3.59463447E-5"/>
                  </value>
                  <value>
                    <simpleValue value="-6.60665173E-5"/>
                  </value>
                  <value>
                    <simpleValue value="2.8001464E-11"/>
                  </value>
                  <value>
                    <simpleValue value="1.47906528E-3"/>
                  </value>
                  <value>
                    <simpleValue value="0.19232896"/>
                  </value>
                  <value>
                    <simpleValue value="0.249617293"/>
                  </value>
                  <value>
                    <simpleValue value="0.147476986"/>
                  </value>
                  <value>
                    <simpleValue value="-5.53779182E-6"/>
                  </value>
                  <value>
                    <simpleValue value="3.59463447E-5"/>
                  </value>
                  <value>
                    <simpleValue value="-0.249617293"/>
                  </value>
                  <value>
                    <simpleValue value="0.73962003"/>
                  </value>
                  <value>
                    <simpleValue value="-0.351952851"/>
                  </value>
                  <value>
                    <simpleValue value="-5.74795195E-6"/>
                  </value>
                  <value>
                    <simpleValue value="-6.60665173E-5"/>
                  </value>
                  <value>
                    <simpleValue value="0.147476986"/>
                  </value>
                  <value>
                    <simpleValue value="0.351952851"/>
                  </value>
                  <value>
                    <simpleValue value="0.0892380774"/>
                  </value>
                  <value>
                    <simpleValue value="1.34905873E-4"/>
                  </value>
                  <value>
                    <simpleValue value="2.57311793E-12"/>
                  </value>
                  <value>
                    <simpleValue value="5.53778136E-6"/>
                  </value>
                  <value>
                    <simpleValue value="-5.74789419E-6"/>
                  </value>
                  <value>
                    <simpleValue value="-1.34906062E-4"/>
                  </value>
                  <value>
                    <simpleValue value="-5.16384935E-5"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">state matrix, one row per line</xhtml>
              </documentation>
            </variable>
            <variable name="B_E">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value>
                    <simpleValue value="0.395157009"/>
                  </value>
                  <value>
                    <simpleValue value="-0.726899505"/>
                  </value>
                  <value>
                    <simpleValue value="-0.0171336737"/>
                  </value>
                  <value>
                    <simpleValue value="0.0321478583"/>
                  </value>
                  <value>
                    <simpleValue value="1.71476322E-9"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">input vector of the control error</xhtml>
              </documentation>
            </variable>
            <variable name="B_S">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value>
                    <simpleValue value="0.0"/>
                  </value>
                  <value>
                    <simpleValue value="0.0"/>
                  </value>
                  <value>
                    <simpleValue value="0.0"/>
                  </value>
                  <value>
                    <simpleValue value="0.0"/>
                  </value>
                  <value>
                    <simpleValue value="0.0"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">input vector of the applied control u_sat</xhtml>
              </documentation>
            </variable>
            <variable name="C">
              <type>
                <array>
                  <dimension lower="1" upper="5"/>
                  <baseType>
                    <REAL/>
                  </baseType>
                </array>
              </type>
              <initialValue>
                <arrayValue>
                  <value>
                    <simpleValue value="0.395157009"/>
                  </value>
                  <value>
                    <simpleValue value="-0.726899505"/>
                  </value>
                  <value>
                    <simpleValue value="0.0171336737"/>
                  </value>
                  <value>
                    <simpleValue value="0.0321478583"/>
                  </value>
                  <value>
                    <simpleValue value="-1.6722782E-9"/>
                  </value>
                </arrayValue>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">output row</xhtml>
              </documentation>
            </variable>
            <variable name="D">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="-0.0"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">feedthrough of the control error</xhtml>
              </documentation>
            </variable>
            <variable name="U_MIN">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="-1.5"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">lower control limit; in V</xhtml>
              </documentation>
            </variable>
            <variable name="U_MAX">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="1.5"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">upper control limit; in V</xhtml>
              </documentation>
            </variable>
            <variable name="U0">
              <type>
                <REAL/>
              </type>
              <initialValue>
                <simpleValue value="4.99399996"/>
              </initialValue>
              <documentation>
                <xhtml xmlns="http://www.w3.org/1999/xhtml">operating point u0 of the actuator command (absolute units); in V</xhtml>
              </documentation>
            </variable>
          </localVars>
          <documentation>
            <xhtml xmlns="http://www.w3.org/1999/xhtml">FB_MuController: discrete robust controller for IEC 61131-3.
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
              u_sat and u_valve in V (the config&#39;s y_unit, u_unit).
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
Power-up    : states zero, no update pending.</xhtml>
          </documentation>
        </interface>
        <body>
          <ST>
            <xhtml xmlns="http://www.w3.org/1999/xhtml">e := r - y;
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
u_valve := u_abs;</xhtml>
          </ST>
        </body>
      </pou>
    </pous>
  </types>
  <instances>
    <configurations/>
  </instances>
</project>
