# The published values of Schuler, Prasad, Kiselev, Sofge: "Seasonal Station-Keeping of Short Duration
# High Altitude Balloons using Deep Reinforcement Learning" (real SW USA data, 2023), by the paper's
# table numbers. The report's HTML tables (hab.report.html) show each beside the measured column group
# named in `beside` (the first group the CSV has: the tables' columns may carry an episode-set prefix).
# Values are as printed: percent for Table 3, forecast scores and TWR50 as fractions (0-1).
tables:
  3:
    title: Percentage of Forecast Scores of Zero from 10,000 Samples
    csv: forecast_score_zero
    beside:
      forecast_zero_pct: [forecast_zero_pct]
      synthetic_zero_pct: [synthetic_zero_pct]
    values:
      2023-01: {forecast_zero_pct: 34.3, synthetic_zero_pct: 19.2}
      2023-04: {forecast_zero_pct: 23.3, synthetic_zero_pct: 6.49}
      2023-07: {forecast_zero_pct: 8.56, synthetic_zero_pct: 0.18}
      2023-10: {forecast_zero_pct: 73.4, synthetic_zero_pct: 38.1}
  4:
    title: Mean ERA5 & Synthetic Model Forecast Scores
    csv: forecast_score_mean
    beside:
      forecast: [forecast]
      synthetic: [synthetic]
      difference: [difference]
    values:
      2023-01: {forecast: {mean: 0.388, sd: 0.21}, synthetic: {mean: 0.529, sd: 0.26}, difference: {mean: 0.141, sd: 0.17}}
      2023-04: {forecast: {mean: 0.332, sd: 0.19}, synthetic: {mean: 0.632, sd: 0.23}, difference: {mean: 0.299, sd: 0.19}}
      2023-07: {forecast: {mean: 0.545, sd: 0.23}, synthetic: {mean: 0.736, sd: 0.18}, difference: {mean: 0.191, sd: 0.19}}
      2023-10: {forecast: {mean: 0.196, sd: 0.13}, synthetic: {mean: 0.399, sd: 0.23}, difference: {mean: 0.203, sd: 0.19}}
  5:
    title: Overall Mean and Standard Deviation TWR50 Station Keeping Performance for four months in 2023
    csv: twr50
    # The paper evaluates the episodes whose forecast score is above 0 (its mean FS equal Table 4's ERA5 means).
    beside:
      twr50: [counted_twr50, twr50]
      fs: [counted_fs, fs_gt0, fs]
    values:
      2023-01: {twr50: {mean: 0.20, sd: 0.25}, fs: {mean: 0.38, sd: 0.21}}
      2023-04: {twr50: {mean: 0.39, sd: 0.31}, fs: {mean: 0.33, sd: 0.20}}
      2023-07: {twr50: {mean: 0.51, sd: 0.31}, fs: {mean: 0.54, sd: 0.23}}
      2023-10: {twr50: {mean: 0.31, sd: 0.23}, fs: {mean: 0.19, sd: 0.13}}
