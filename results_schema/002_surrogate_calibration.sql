-- 002: fitted surrogates and calibrations (issue 7). A surrogate row carries everything needed
-- to predict (model_json reloads bit-identically) plus what it was trained on and how well it
-- cross-validated; a calibration row is one `lpbf calibrate` run, calib_eval every objective
-- evaluation it made (on the solver or on its surrogate), with the solver cases behind it.

CREATE TABLE surrogate (
  model_id          INTEGER PRIMARY KEY,
  campaign_id       INTEGER REFERENCES campaign,   -- NULL: trained outside a campaign
  kind              TEXT NOT NULL CHECK (kind IN ('gp','quadratic')),
  inputs_json       TEXT NOT NULL CHECK (json_valid(inputs_json)),  -- dotted scene keys, in order
  response          TEXT NOT NULL,                 -- dotted summary.json path, e.g. melt_pool.depth_m
  training_sha256   TEXT NOT NULL,
  training_points   INTEGER NOT NULL,
  hyper_json        TEXT NOT NULL CHECK (json_valid(hyper_json)),
  cv_folds          INTEGER,
  cv_rmse           REAL,                          -- response units
  cv_relative_rmse  REAL,                          -- cv_rmse / sd of the responses
  cv_json           TEXT CHECK (cv_json IS NULL OR json_valid(cv_json)),
  model_json        TEXT NOT NULL CHECK (json_valid(model_json)),
  created_utc       TEXT NOT NULL
) STRICT;

CREATE TABLE calibration (
  calibration_id      INTEGER PRIMARY KEY,
  name                TEXT NOT NULL,
  campaign_id         INTEGER REFERENCES campaign,  -- the campaign its solver cases belong to
  calibration_path    TEXT NOT NULL,
  calibration_toml    TEXT NOT NULL,
  data_path           TEXT NOT NULL,
  data_sha256         TEXT NOT NULL,
  mode                TEXT NOT NULL CHECK (mode IN ('direct','surrogate')),
  algorithm           TEXT NOT NULL,
  status              TEXT NOT NULL CHECK (status IN ('running','done','failed')),
  reason              TEXT,
  chi2                REAL,
  solver_evaluations  INTEGER,                     -- parameter vectors run on the solver
  solver_cases        INTEGER,                     -- distinct solver cases behind them
  result_json         TEXT CHECK (result_json IS NULL OR json_valid(result_json)),  -- what --out writes
  started_utc         TEXT NOT NULL,
  finished_utc        TEXT
) STRICT;

CREATE TABLE calib_eval (
  calibration_id  INTEGER NOT NULL REFERENCES calibration,
  iter            INTEGER NOT NULL,
  params_json     TEXT NOT NULL CHECK (json_valid(params_json)),     -- dotted key -> value
  simulated_json  TEXT NOT NULL CHECK (json_valid(simulated_json)),  -- per observation, SI (null: failed)
  chi2            REAL NOT NULL,
  on_surrogate    INTEGER NOT NULL CHECK (on_surrogate IN (0, 1)),
  case_ids_json   TEXT CHECK (case_ids_json IS NULL OR json_valid(case_ids_json)),  -- per data row
  PRIMARY KEY (calibration_id, iter)
) STRICT;
