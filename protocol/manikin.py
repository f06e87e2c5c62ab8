"""The manikin's default sensor layout: one table for firmware, CFD shim, host and docs.

Each entry is ``(name, location)``; ``location`` is the body part used for the vertical
temperature difference (``head`` and ``ankle``) and for whole-body weighting. Sites follow the
thermoreceptor density of the skin (seed paper, section 3.1 and Figure 2): dense on the face,
hands and feet, sparse on the trunk. A device's configuration may rename sites; the host only
trusts the CHANNEL descriptors it receives.
"""

GROUP_FAST = 0
GROUP_SLOW = 1
GROUP_NAMES = ("fast", "slow")
DEFAULT_RATE_MHZ = (10000, 1000)  # fast 10 Hz, slow 1 Hz, in milli-hertz
MAX_RATE_MHZ = (20000, 2000)

# Air velocity and temperature probes (seed paper, Table 2).
ANEMOMETER_PROBES = (
    ("Forehead", "head"),
    ("Neck left", "neck"),
    ("Neck right", "neck"),
    ("Torso middle", "chest"),
    ("Abdomen left", "abdomen"),
    ("Abdomen right", "abdomen"),
    ("Lower leg left", "lower_leg"),
    ("Lower leg right", "lower_leg"),
)

# Thermocouple sites, 32 of them.
THERMOCOUPLE_SITES = (
    ("Forehead", "head"),
    ("Cheek left", "head"),
    ("Cheek right", "head"),
    ("Chin", "head"),
    ("Neck front", "neck"),
    ("Neck back", "neck"),
    ("Chest left", "chest"),
    ("Chest right", "chest"),
    ("Upper back", "back"),
    ("Lower back", "back"),
    ("Upper arm left", "upper_arm"),
    ("Upper arm right", "upper_arm"),
    ("Forearm left", "forearm"),
    ("Forearm right", "forearm"),
    ("Hand back left", "hand"),
    ("Hand back right", "hand"),
    ("Palm left", "hand"),
    ("Palm right", "hand"),
    ("Finger left", "hand"),
    ("Finger right", "hand"),
    ("Thigh left", "thigh"),
    ("Thigh right", "thigh"),
    ("Knee left", "knee"),
    ("Knee right", "knee"),
    ("Shin left", "lower_leg"),
    ("Shin right", "lower_leg"),
    ("Calf left", "lower_leg"),
    ("Calf right", "lower_leg"),
    ("Ankle left", "ankle"),
    ("Ankle right", "ankle"),
    ("Foot left", "foot"),
    ("Foot right", "foot"),
)

OPERATIVE_PROBE = ("Operative temperature", "chest")
HUMIDITY_PROBE = ("Humidity", "chest")
BAROMETER = ("Ambient pressure", "chest")

# Quantities and units as they appear in CHANNEL descriptors.
Q_VELOCITY = "velocity"
Q_AIR_TEMPERATURE = "air_temperature"
Q_OPERATIVE_TEMPERATURE = "operative_temperature"
Q_RELATIVE_HUMIDITY = "relative_humidity"
Q_PRESSURE = "pressure"
UNITS = {
    Q_VELOCITY: "m/s",
    Q_AIR_TEMPERATURE: "C",
    Q_OPERATIVE_TEMPERATURE: "C",
    Q_RELATIVE_HUMIDITY: "%",
    Q_PRESSURE: "Pa",
}

# Sensor types as they appear in CHANNEL descriptors.
S_ANEMOMETER = "anemometer"
S_THERMOCOUPLE = "thermocouple"
S_OPERATIVE = "ellipsoid_pt100"
S_HYGROMETER = "sht4x"
S_BAROMETER = "bmp280"
