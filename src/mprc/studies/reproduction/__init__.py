"""The paper's section 4 reproduced (`mprc reproduce`): its published values (`paper`), the disturbances
calibrated to them (`disturbance_calibration`), the four cases (`cases`), Figures 9-11 and 13-16 (`figures`), the
whole run (`reproduce`) and its HTML report (`report`)."""
