# Station keeping on real winds: Tucson's radiosonde months (docs/real-winds.md). Merged over
# config/config.yaml:
#   snakemake -c2 real_winds --configfile config/config.yaml config/tucson.yaml
# (config/tucson_quick.yaml after it: the reduced scale the docs' numbers were measured at).
#
# The truth cube is built by the pipeline's own rules (250 m binning, nearest station, Gaussian
# smoothing, 00Z/12Z snapshots warped 3 h apart, read between snapshots as
# winds.time_interpolation says) from the held UWyo pages of ONE station: every grid column is
# that station's, so the cube is HORIZONTALLY UNIFORM and changes only with altitude and time. A
# balloon's position matters only for its distance to the station to keep, not for its winds.
# There is no ERA5 for these months: the observed forecast is real_winds.forecast (persistence:
# the previous ascent, 12 h old; synthetic: the truth at the forecast levels).
#
# More pages: drop UWyo TEXT:LIST month pages named *_YYYY-MM.txt or *_YYYY-MM.txt.gz into
# real.soundings_dir and list the months below; no code change. A month without a page, or a test
# year without months, is an error when the workflow starts.
source: real
months: ["2016-01", "2016-04", "2016-07", "2016-10",
         "2017-01", "2017-04", "2017-07", "2017-10",
         "2018-01", "2018-04", "2018-07", "2018-10",
         "2019-01", "2019-04", "2019-07", "2019-10"]
# A box around the station that holds the 150 km arena with margin (the winds are uniform in it).
region: {lat_min: 30.5, lat_max: 34.0, lon_min: -113.0, lon_max: -109.0, name: tucson}
stations:
  - {id: TUS, wmo: 72274, name: "Tucson, AZ", lat: 32.23, lon: -110.96, elevation_m: 751}
real:
  soundings_dir: resources/real/tucson
real_winds:
  forecast: persistence
  test_years: [2019]
  min_ascent_days: 2
eval:
  # Table 5's protocol with the forecast planner beside it (it plans in the observed forecast)
  policies: [dqn, dqn_ensemble, stay, random, greedy, forecast_planner, oracle]
  # no other years or regions here: the profile's own years are the other years
  other_years: []
regions: {}
