{%- if plc_coder -%}
CASE ssMethodType OF
    0: (* SS_INITIALIZE: the power-up state *)
        {{ zero_states|indent(8) }}
        e_prev := {{ zero }};
        pending := FALSE;
{%- if prefilter %}
        r_f := {{ zero }};
{%- endif %}
        u := {{ zero }};
        u_limited := LIMIT({{ u_min }}, {{ zero }}, {{ u_max }});
        {{ valve|indent(8) }}
    1: (* SS_STEP *)
        {{ step|indent(8) }}
END_CASE;
{%- else -%}
{{ step }}
{%- endif -%}
