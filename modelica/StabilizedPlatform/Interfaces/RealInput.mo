within StabilizedPlatform.Interfaces;
connector RealInput = input Real "Real signal input connector";
