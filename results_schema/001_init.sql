-- 001: the campaign store (docs/design.md §3.3, adapted to lpbf). Applied once, by the
-- writer (`campaign run/extend`), inside one transaction, before any case starts.
-- Conventions: STRICT tables; SI units in column names; the JSON that was hashed or reported is
-- kept beside the typed columns, so nothing is lost when a new quantity appears.

CREATE TABLE campaign (
  campaign_id  INTEGER PRIMARY KEY,
  name         TEXT NOT NULL UNIQUE,
  description  TEXT NOT NULL DEFAULT '',
  created_utc  TEXT NOT NULL
) STRICT;

-- Every design text a campaign was run (batch 0) or extended (batch 1, 2, ...) with.
CREATE TABLE design (
  campaign_id      INTEGER NOT NULL REFERENCES campaign,
  batch            INTEGER NOT NULL,
  design_path      TEXT NOT NULL,
  design_toml      TEXT NOT NULL,
  base_scene_json  TEXT NOT NULL CHECK (json_valid(base_scene_json)),
  fingerprint      TEXT NOT NULL,      -- sha256(design text, resolved base scene, points file)
  sampler          TEXT NOT NULL CHECK (sampler IN ('grid','list','lhs','sobol','oat')),
  samples          INTEGER NOT NULL,   -- points generated in this batch (before constraints)
  sobol_offset     INTEGER NOT NULL,   -- sequence index of this batch's first Sobol point
  seed             INTEGER NOT NULL,
  scramble         INTEGER NOT NULL,
  policy           TEXT NOT NULL CHECK (policy IN ('abort','retry','continue')),
  retries          INTEGER NOT NULL,
  timeout_s        REAL NOT NULL,
  solver_json      TEXT NOT NULL CHECK (json_valid(solver_json)),
  solver_identity  TEXT NOT NULL,
  added_utc        TEXT NOT NULL,
  PRIMARY KEY (campaign_id, batch)
) STRICT;

CREATE TABLE factor (
  campaign_id  INTEGER NOT NULL REFERENCES campaign,
  batch        INTEGER NOT NULL,
  position     INTEGER NOT NULL,
  key          TEXT NOT NULL,          -- dotted scene key
  levels_json  TEXT CHECK (levels_json IS NULL OR json_valid(levels_json)),
  lower        REAL,
  upper        REAL,
  scale        TEXT NOT NULL CHECK (scale IN ('linear','log')),
  count        INTEGER,
  PRIMARY KEY (campaign_id, batch, key)
) STRICT;

-- Beds by content hash of what they depend on (powder.*, domain.*, solver identity).
CREATE TABLE bed (
  bed_id       TEXT PRIMARY KEY,
  inputs_json  TEXT NOT NULL CHECK (json_valid(inputs_json)),
  status       TEXT NOT NULL CHECK (status IN ('running','ok','failed')),
  reason       TEXT,
  path         TEXT,
  bytes        INTEGER,
  sha256       TEXT,
  stdout_json  TEXT,                   -- what `lpbf bed` printed (grains, packing fraction, ...)
  exit_code    INTEGER,
  term_signal  INTEGER,
  wall_s       REAL,
  stderr_tail  TEXT,
  workdir      TEXT NOT NULL,
  host         TEXT NOT NULL,
  started_utc  TEXT NOT NULL,
  finished_utc TEXT
) STRICT;

-- One row per unique physical case: id = sha256(key_json), key_json = {"scene": resolved scene,
-- "solver": identity}. The process-window axes are copied into typed, indexed columns.
CREATE TABLE case_ (
  case_id            TEXT PRIMARY KEY,
  key_json           TEXT NOT NULL CHECK (json_valid(key_json)),
  solver_identity    TEXT NOT NULL,
  bed_id             TEXT,             -- NULL: bare plate or a given bed file
  power_W            REAL,
  speed_m_per_s      REAL,
  spot_diameter_m    REAL,
  absorptivity       REAL,
  layer_thickness_m  REAL,             -- NULL: bare plate
  spacing_m          REAL,
  powder_seed        INTEGER,
  created_utc        TEXT NOT NULL
) STRICT;
CREATE INDEX case_window ON case_(power_W, speed_m_per_s);

-- The generated design points, in order, including those a constraint dropped.
CREATE TABLE point (
  campaign_id  INTEGER NOT NULL REFERENCES campaign,
  point_index  INTEGER NOT NULL,
  batch        INTEGER NOT NULL,
  values_json  TEXT NOT NULL CHECK (json_valid(values_json)),
  case_id      TEXT REFERENCES case_,  -- NULL when dropped
  dropped_by   TEXT,                   -- the constraint that dropped it
  PRIMARY KEY (campaign_id, point_index)
) STRICT;
CREATE INDEX point_case ON point(case_id);

-- Every run of a case, failed or not, with its provenance. Status is derived from attempts.
CREATE TABLE attempt (
  attempt_id           INTEGER PRIMARY KEY,
  case_id              TEXT NOT NULL REFERENCES case_,
  attempt_no           INTEGER NOT NULL,
  campaign_id          INTEGER NOT NULL REFERENCES campaign,
  status               TEXT NOT NULL CHECK (status IN
                         ('running','ok','diverged','failed','crashed','timeout','nonfinite','lost','cancelled')),
  reason               TEXT,
  exit_code            INTEGER,
  term_signal          INTEGER,
  wall_s               REAL,
  cpu_user_s           REAL,
  cpu_sys_s            REAL,
  max_rss_kB           INTEGER,
  stderr_tail          TEXT,
  workdir              TEXT NOT NULL,
  host                 TEXT NOT NULL,
  pid                  INTEGER,
  pid_start_ticks      INTEGER,        -- with pid: identifies an orphan after a manager crash
  worker               INTEGER NOT NULL, -- local slot, or MPI rank
  threads              INTEGER NOT NULL, -- OMP_NUM_THREADS given to the solver
  started_utc          TEXT NOT NULL,
  finished_utc         TEXT,
  solver_command_json  TEXT NOT NULL CHECK (json_valid(solver_command_json)),
  solver_version       TEXT NOT NULL,  -- `solver --version` (lpbf: version + git describe)
  solver_binary_sha256 TEXT NOT NULL,
  scene_sha256         TEXT NOT NULL,  -- sha256 of the canonical resolved scene alone
  seed                 INTEGER,        -- powder.seed (NULL: bare plate)
  engine_version       TEXT NOT NULL,
  UNIQUE (case_id, attempt_no)
) STRICT;
CREATE INDEX attempt_running ON attempt(status) WHERE status = 'running';
CREATE INDEX attempt_case ON attempt(case_id, attempt_no);

-- The solver's summary.json of a finished case: typed columns plus the full JSON.
CREATE TABLE result (
  case_id                   TEXT PRIMARY KEY REFERENCES case_,
  attempt_id                INTEGER NOT NULL REFERENCES attempt,
  status                    TEXT NOT NULL CHECK (status IN ('ok','diverged')),
  reason                    TEXT,
  melt_width_m              REAL,
  melt_depth_m              REAL,
  melt_length_m             REAL,
  max_T_K                   REAL,
  melted_volume_m3          REAL,
  keyhole_depth_m           REAL,
  regime                    TEXT,
  regime_criterion          TEXT,
  cooling_median_K_per_s    REAL,
  cooling_p90_K_per_s       REAL,
  cooling_max_K_per_s       REAL,
  cooling_definition        TEXT,
  beta                      REAL,      -- final mean fractions over the melted region
  alpha_ms                  REAL,
  alpha_wid                 REAL,
  alpha_gb                  REAL,
  bed_beta                  REAL,      -- ... and over the whole bed
  bed_alpha_ms              REAL,
  bed_alpha_wid             REAL,
  bed_alpha_gb              REAL,
  laser_absorbed_J          REAL,
  stored_J                  REAL,
  radiated_J                REAL,
  plate_J                   REAL,
  evaporated_J              REAL,
  energy_balance_error_rel  REAL,
  grains                    INTEGER,
  particles                 INTEGER,
  steps                     INTEGER,
  solver_wall_s             REAL,
  per_module_s_json         TEXT,
  physics_json              TEXT,
  summary_json              TEXT NOT NULL CHECK (json_valid(summary_json))
) STRICT;
CREATE INDEX result_regime ON result(regime);

-- Files a case produced (HDF5 fields, XDMF, the summary), referenced by path and checksum.
CREATE TABLE artifact (
  case_id  TEXT NOT NULL REFERENCES case_,
  kind     TEXT NOT NULL,              -- file name: summary.json, fields.h5, fields.xdmf, ...
  path     TEXT NOT NULL,
  bytes    INTEGER NOT NULL,
  sha256   TEXT NOT NULL,
  PRIMARY KEY (case_id, kind)
) STRICT;

-- Manager runs: who is (or was) writing, with how many slots; status uses it for the ETA.
CREATE TABLE run (
  run_id         INTEGER PRIMARY KEY,
  campaign_id    INTEGER NOT NULL REFERENCES campaign,
  host           TEXT NOT NULL,
  pid            INTEGER NOT NULL,
  jobs           INTEGER NOT NULL,
  mpi_ranks      INTEGER NOT NULL,
  started_utc    TEXT NOT NULL,
  heartbeat_utc  TEXT NOT NULL,
  finished_utc   TEXT,
  outcome        TEXT
) STRICT;

-- Latest attempt of every case.
CREATE VIEW latest_attempt AS
  SELECT a.* FROM attempt a
  WHERE a.attempt_no = (SELECT max(attempt_no) FROM attempt b WHERE b.case_id = a.case_id);
