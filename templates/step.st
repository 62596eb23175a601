{% if !prefilter_start.is_empty() -%}
{{ prefilter_start }}
{% endif -%}
e := {{ reference }} - y;
{% if !inverse.is_empty() -%}
{{ inverse }}
{% endif -%}
IF enable THEN
    IF reset THEN
        (* reset state, no pending update *)
        {{ reset_states|indent(8) }}
    ELSIF pending THEN
        (* x[k] = A x[k-1] + B_e e[k-1] + B_s u_sat[k-1], through x_next *)
        {{ update|indent(8) }}
    END_IF;
    {{ output|indent(4) }}
    e_prev := e;
    pending := TRUE;
ELSE
    (* disabled: reset state, no pending update, zero output *)
    {{ reset_states|indent(4) }}
    pending := FALSE;
    u := {{ zero }};
END_IF;
u_limited := LIMIT({{ u_min }}, u, {{ u_max }});
{{ valve }}{% if !prefilter_update.is_empty() %}
{{ prefilter_update }}{% endif %}
