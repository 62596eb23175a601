{#-
  The reference prefilter (src/codegen/prefilter.rs), as
  ReferenceController::step computes it. `start`: r_f := r where the
  controller starts (no update pending, a reset) and while disabled;
  otherwise r_f for the next call, r_f + g (r - r_f), which ends at r
  exactly where its step rounds to nothing.
-#}
{%- if start -%}
(* reference prefilter: it starts at r, so the first call does not kick *)
IF reset OR NOT pending OR NOT enable THEN
    r_f := r;
END_IF;
{%- else -%}
(* reference prefilter for the next call: first-order lag (ZOH); settled at r
   exactly once its step rounds to nothing *)
r_f_next := r_f + {{ gain }} * (r - r_f);
IF r_f_next = r_f THEN
    r_f := r;
ELSE
    r_f := r_f_next;
END_IF;
{%- endif -%}
