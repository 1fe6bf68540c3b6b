within StabilizedPlatform;
package Sources "Signal voltage source, Dryden turbulence filters, aircraft gust response, engine vibration"
end Sources;
