# JSON Schema (draft 2020-12) of deviations.yaml, the record of departures from the paper.
$schema: https://json-schema.org/draft/2020-12/schema
type: object
additionalProperties: false
required: [elements]
properties:
  elements:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [element, paper, authors, hab, why]
      # an element has a toggle that measures it or says why it has none, never both
      oneOf:
        - required: [toggle]
        - required: [not_toggled]
      properties:
        element: {type: string, minLength: 1, description: "the element's name, a row of docs/deviations.md"}
        paper: {type: string, minLength: 1, description: "the paper's value and where in the paper it stands"}
        authors: {type: string, minLength: 1, description: "the authors' value and the file @ commit it was read in"}
        hab: {type: string, minLength: 1, description: "hab's default (config/config.yaml)"}
        why: {type: string, minLength: 1}
        not_toggled: {type: string, minLength: 1, description: "why no toggle measures it"}
        toggle:
          type: object
          additionalProperties: false
          required: [name, scope, overlay, note]
          properties:
            name: {type: string, pattern: "^[a-z][a-z0-9_]*$", description: "its folder under results/deviations/"}
            scope: {enum: [score, eval, train, winds]}
            overlay: {type: object, minProperties: 1, description: "a config overlay (config/schema.yaml)"}
            note: {type: string, minLength: 1}
            metric:
              enum: [dqn_twr50, forecast_zero_pct, synthetic_zero_pct, forecast_mean, synthetic_mean, difference_mean]
            cost: {type: string, minLength: 1}
