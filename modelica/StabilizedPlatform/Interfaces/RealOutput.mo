within StabilizedPlatform.Interfaces;
connector RealOutput = output Real "Real signal output connector";
