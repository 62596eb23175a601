{#-
  A counted FOR loop of the loop form, or its only pass as straight-line code.

  `l` is a `CountedLoop` (src/codegen/templates/statements.rs); the body, written once
  by the caller, names its index `l.at(k)`: `p + 1` inside the loop, the
  number itself in straight-line code.

  Known-compiler rule: a FOR loop whose bounds make exactly one pass is never
  emitted. matiec, the IEC 61131-3 to C compiler behind Beremiz and OpenPLC
  (at commit 6bb2c339, since its commit 8a06b3b of 2024-06-03), tests the
  next counter value before the first pass and so runs `FOR i := 1 TO 1 DO`
  zero times, where IEC 61131-3 runs it once; the one pass is written out
  instead, which every compiler evaluates alike. A loop of no pass writes
  nothing.
-#}
{%- macro counted_loop(l) -%}
{%- if l.repeats() -%}
{%- let body = caller() -%}
FOR {{ l.counter }} := {{ l.first }} TO {{ l.last }}{% if l.step != 1 %} BY {{ l.step }}{% endif %} DO
    {{ body|indent(4) }}
END_FOR;
{%- else if l.passes() == 1 -%}
{{ caller() }}
{%- endif -%}
{%- endmacro -%}
